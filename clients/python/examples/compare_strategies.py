#!/usr/bin/env python3
"""Plan the default task with `direct_global` and `two_stage`; print each motor's maximum current
and save current plots like Figs. 4-5 of da Silva & Santos (2019), with the drives' limits.

    python examples/compare_strategies.py --url http://127.0.0.1:8080 --token PLANNER_TOKEN --out out/

Writes OUT/currents_<strategy>.png (revolute and prismatic motors in separate panels, ±continuous
and ±peak current limits of the service's default robot dashed) and OUT/max_current.png (maximum
current per motor, both strategies side by side). The task is model/data/task.default.json of this
repository unless --task is given. --sample-period and --max-evaluations make a quicker, coarser
run (CI uses them); without them the service's defaults apply.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
try:
    import redres_lab  # noqa: F401
except ImportError:  # run from a checkout without `pip install`
    sys.path.insert(0, str(HERE.parent))

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from redres_lab import INPUT_NAMES, Redres, RedresError, default_task_path, load_doc  # noqa: E402
from redres_lab.plots import drive_limits, plot_currents  # noqa: E402


def parse_args(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--url", default=os.environ.get("REDRES_URL", "http://127.0.0.1:8080"))
    ap.add_argument("--token", default=os.environ.get("REDRES_TOKEN"), help="planner token (or $REDRES_TOKEN)")
    ap.add_argument("--out", default="out", help="directory for the PNG files")
    ap.add_argument("--task", help="task JSON (default: model/data/task.default.json)")
    ap.add_argument("--strategies", default="direct_global,two_stage")
    ap.add_argument("--settings", help="settings JSON file, applied to every strategy")
    ap.add_argument("--sample-period", type=float, help="override the task's sample period (s)")
    ap.add_argument("--max-evaluations", type=int, help="direct_global evaluation budget")
    ap.add_argument("--timeout", type=float, default=1800.0, help="seconds to wait for each job")
    ap.add_argument("--no-progress", action="store_true")
    a = ap.parse_args(argv)
    if not a.token:
        ap.error("--token (or $REDRES_TOKEN) is required")
    return a


def main(argv=None) -> int:
    a = parse_args(argv)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    task = load_doc(a.task or default_task_path(HERE), "task")
    if a.sample_period:
        task["sample_period"] = a.sample_period
    settings = load_doc(a.settings, "settings") if a.settings else {}
    if a.max_evaluations:
        settings.setdefault("direct_global", {})["max_evaluations"] = a.max_evaluations
    strategies = [s.strip() for s in a.strategies.split(",") if s.strip()]

    with Redres(a.url, a.token) as r:
        robot = r.default_robot()
        # submit all first: the service plans them concurrently
        ids = {s: r.submit(task, s, settings=settings or None) for s in strategies}
        plans = {}
        for s, job_id in ids.items():
            print(f"{s}: job {job_id}", file=sys.stderr)
            r.wait(job_id, progress=not a.no_progress, timeout=a.timeout)
            plans[s] = r.plan(job_id)

    limits = drive_limits(robot)
    print(f"task: {task.get('name', a.task or 'default')}, {len(next(iter(plans.values())).t)} samples")
    print(
        "drive limits (A): revolute continuous/peak "
        f"{max(limits['revolute']['continuous']):g}/{max(limits['revolute']['peak']):g}, "
        f"prismatic {max(limits['prismatic']['continuous']):g}/{max(limits['prismatic']['peak']):g}"
    )
    print("maximum |current| per motor (A), mechanism + rotor inertia:")
    print(f"  {'strategy':<15}" + "".join(f"{n:>8}" for n in INPUT_NAMES) + f"{'max κ(A′)':>11}  feasible")
    for s, p in plans.items():
        mc = p.max_current
        cells = "".join(f"{v:8.3f}" for v in mc) + "".join(f"{'-':>8}" for _ in range(6 - len(mc)))
        print(f"  {s:<15}{cells}{p.max_cond_a:11.2f}  {p.feasible}")

    written = []
    for s, p in plans.items():
        fig = plot_currents(p, robot, title=f"Predicted motor currents, {s} ({task.get('name', 'task')}, Δt = {task['sample_period']:g} s)")
        path = out / f"currents_{s}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        written.append(path)

    # both strategies' maxima side by side
    fig, ax = plt.subplots(figsize=(8, 3.6))
    width = 0.8 / max(1, len(plans))
    x = np.arange(6)
    for k, (s, p) in enumerate(plans.items()):
        mc = np.full(6, np.nan)
        mc[: len(p.max_current)] = p.max_current
        ax.bar(x + (k - (len(plans) - 1) / 2) * width, mc, width, label=s)
    ax.axhline(max(limits["revolute"]["continuous"]), color="0.35", ls="--", lw=1.2, label="continuous limit")
    ax.axhline(max(limits["revolute"]["peak"]), color="tab:red", ls="--", lw=1.2, label="peak limit")
    ax.set_xticks(x, INPUT_NAMES)
    ax.set_xlabel("motor")
    ax.set_ylabel("max |current| (A)")
    ax.set_title("Maximum current per motor over the task", fontsize=11)
    ax.grid(True, axis="y", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    path = out / "max_current.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    written.append(path)
    for p in written:
        print(f"wrote {p}")
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except RedresError as e:
        print(f"error: {e}", file=sys.stderr)
        sys.exit(1)
