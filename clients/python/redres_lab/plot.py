"""The paper's figures from a plan, one call each (matplotlib: ``pip install 'redres-client[plot]'``).

Why it exists: every lab notebook redraws the same figures of da Silva & Santos (2019) — joint
trajectories, carriage motion, the metric traces, det A, torques and currents against the drive
limits, manipulator snapshots, and the comparison of strategies. Each function takes a
:class:`~redres_lab.PlanArrays` (and, where limits or geometry are drawn, the robot: a
``redres_client`` ``RobotSpec`` or its JSON dict, e.g. ``r.default_robot()``), returns the
matplotlib ``Figure`` and leaves saving to the caller (``fig.savefig("x.png", dpi=120)``).
Angles are drawn in degrees, lengths in mm, and every axis says its unit.

::

    from redres_lab import plot
    plot.joints(p); plot.carriages(p, robot); plot.metrics(p); plot.det_a(p)
    plot.torques_currents(p, robot); plot.snapshots(p, robot, times=[0, 0.65, 1.3])
    fig, table = plot.compare({"direct_global": p1, "two_stage": p2}, robot)
    plot.current_overlay(record, {"nominal": p, "calibrated": p_cal})   # after redres identify
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from .arrays import PlanArrays
from .plots import _limit_lines, drive_limits, plot_currents

__all__ = [
    "carriages",
    "compare",
    "comparison_table",
    "current_overlay",
    "currents",
    "det_a",
    "joints",
    "metrics",
    "snapshots",
    "torques_currents",
    "drive_limits",
]

_COLORS = ("tab:blue", "tab:orange", "tab:green")
_STRATEGY_COLORS = {
    "non_redundant": "tab:gray",
    "direct_global": "tab:blue",
    "local": "tab:green",
    "two_stage": "tab:red",
    "evaluation": "tab:purple",
}

#: The functions' shared look: small, readable, no legend over data.
_LEGEND = {"fontsize": 8, "framealpha": 0.9}


def _plt():
    import matplotlib.pyplot as plt

    return plt


def _robot_dict(robot: Any) -> dict[str, Any]:
    return robot.to_dict() if hasattr(robot, "to_dict") else dict(robot)


def _title(fig, plan: PlanArrays, what: str, title: str | None) -> None:
    task = f", {plan.task_name}" if plan.task_name else ""
    fig.suptitle(title or f"{what}: {plan.strategy}{task}", fontsize=11)


def _finish_time_axis(ax, plan: PlanArrays) -> None:
    ax.set_xlabel("time t (s)")
    if plan.n_samples:
        ax.set_xlim(plan.t[0], plan.t[-1])


def _legend_outside(ax, **kw) -> None:
    """Legend to the right of the axes, so it never covers a curve."""
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0, **{**_LEGEND, **kw})


def joints(plan: PlanArrays, *, title: str | None = None):
    """θ1..θ3 (deg) against time, with θ̇ (deg/s) below: the active revolute inputs."""
    plt = _plt()
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 5.2), sharex=True)
    for i in range(3):
        a1.plot(plan.t, np.degrees(plan.theta[:, i]), color=_COLORS[i], lw=1.6, label=f"θ{i + 1}")
        a2.plot(plan.t, np.degrees(plan.theta_dot[:, i]), color=_COLORS[i], lw=1.4, label=f"θ̇{i + 1}")
    a1.set_ylabel("joint angle θ (deg)")
    a2.set_ylabel("joint rate θ̇ (deg/s)")
    for ax in (a1, a2):
        ax.grid(True, alpha=0.3)
        _legend_outside(ax)
    _finish_time_axis(a2, plan)
    _title(fig, plan, "Active revolute joints", title)
    fig.tight_layout()
    return fig


def carriages(plan: PlanArrays, robot: Any | None = None, *, title: str | None = None):
    """ζ1..ζ3 (mm) against time: the plan (solid), the stage-1 reference ζᴿ of a two-stage plan
    (dashed), and the carriage travel limits of ``robot`` (dotted); ζ̈ (m/s²) below."""
    plt = _plt()
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 5.6), sharex=True, gridspec_kw={"height_ratios": [2, 1]})
    for i in range(3):
        a1.plot(plan.t, 1e3 * plan.zeta[:, i], color=_COLORS[i], lw=1.8, label=f"ζ{i + 1}")
        if plan.reference_zeta is not None:
            a1.plot(plan.t, 1e3 * plan.reference_zeta[:, i], color=_COLORS[i], lw=1.0, ls="--", label=f"ζ{i + 1}ᴿ (stage 1)")
        a2.plot(plan.t, plan.zeta_ddot[:, i], color=_COLORS[i], lw=1.3, label=f"ζ̈{i + 1}")
    if robot is not None:
        chains = _robot_dict(robot)["chains"]
        lo = sorted({c["zeta_min"] for c in chains})
        hi = sorted({c["zeta_max"] for c in chains})
        for k, v in enumerate(lo + hi):
            a1.axhline(1e3 * v, color="0.3", ls=":", lw=1.2, label="travel limits" if k == 0 else None)
    a1.set_ylabel("carriage position ζ (mm)")
    a2.set_ylabel("acceleration ζ̈ (m/s²)")
    for ax in (a1, a2):
        ax.grid(True, alpha=0.3)
        _legend_outside(ax)
    _finish_time_axis(a2, plan)
    _title(fig, plan, "Carriage motion", title)
    fig.tight_layout()
    return fig


_METRIC_LABELS = {
    "phi1": ("φ1 = −κ(A′)", "(–)"),
    "phi2": ("φ2: workspace boundary", "(SI)"),
    "phi3": ("φ3: carriage travel", "(1/m)"),
    "phi4": ("φ4: carriage–platform distance", "(1/m)"),
    "phi5": ("φ5: dynamic index", "(SI)"),
    "cond_j": ("κ(J)", "(–)"),
}


def metrics(plan: PlanArrays, *, title: str | None = None):
    """The metric traces φ1..φ5 (each to be maximised, model/docs/MODEL.md §5) and κ(J), one
    panel each, with each φ's task mean (the value that enters the cost) dashed."""
    plt = _plt()
    fig, axes = plt.subplots(3, 2, figsize=(9, 7), sharex=True)
    for ax, key in zip(axes.flat, _METRIC_LABELS):
        name, unit = _METRIC_LABELS[key]
        v = plan.metrics.get(key)
        if v is None:
            ax.set_visible(False)
            continue
        ax.plot(plan.t, v, color="tab:blue", lw=1.5)
        mean = plan.summary.get(key)
        if isinstance(mean, float) and np.isfinite(mean):
            ax.axhline(mean, color="tab:red", ls="--", lw=1.0, label=f"mean {mean:.4g}")
            ax.legend(loc="best", **_LEGEND)
        ax.set_title(name, fontsize=10, loc="left")
        ax.set_ylabel(f"{'κ(J)' if key == 'cond_j' else 'φ' + key[-1]} {unit}")
        ax.grid(True, alpha=0.3)
    for ax in axes[-1]:
        _finish_time_axis(ax, plan)
    _title(fig, plan, "Metric traces", title)
    fig.tight_layout()
    return fig


def det_a(plan: PlanArrays, *, title: str | None = None):
    """det A against time (m⁴): a sign change is a parallel (type II) singularity, marked with
    the plan's parallel-singularity violations."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(8, 3.6))
    d = plan.metrics.get("det_a", np.full(plan.n_samples, np.nan))
    ax.plot(plan.t, d, color="tab:blue", lw=1.6, label="det A")
    ax.axhline(0.0, color="0.3", lw=0.9)
    first = True
    for v in plan.violations:
        if v.get("kind") == "parallel_singularity" and v.get("t") is not None:
            ax.axvline(v["t"], color="tab:red", ls="--", lw=1.2, label="parallel singularity" if first else None)
            first = False
    ax.set_ylabel("det A (m⁴)")
    ax.ticklabel_format(axis="y", style="sci", scilimits=(-3, 3))
    ax.grid(True, alpha=0.3)
    _legend_outside(ax)
    _finish_time_axis(ax, plan)
    _title(fig, plan, "det A", title)
    fig.tight_layout()
    return fig


def currents(plan: PlanArrays, robot: Any | None = None, *, title: str | None = None, total: bool = True):
    """Motor currents against the drive limits, revolute and prismatic motors in separate panels
    (the paper's Figs. 4–5): :func:`redres_lab.plots.plot_currents`."""
    return plot_currents(plan, robot, title=title, total=total)


def torques_currents(plan: PlanArrays, robot: Any | None = None, *, title: str | None = None, total: bool = True):
    """Actuator torques (N·m; a carriage's is its screw torque) and predicted motor currents (A,
    mechanism + rotor unless ``total=False``) against the drive's ±continuous and ±peak limits:
    revolute motors left, prismatic motors right (3RRR: revolute only)."""
    plt = _plt()
    n = plan.n_inputs
    groups = [("revolute", "revolute motors θ", range(0, min(3, n)), "θ")]
    if n > 3:
        groups.append(("prismatic", "carriage motors ζ", range(3, n), "ζ"))
    limits = drive_limits(robot) if robot is not None else None
    cur = plan.current_total if total else plan.current
    fig, axes = plt.subplots(2, len(groups), figsize=(5.2 * len(groups) + 1.5, 6), sharex=True, squeeze=False)
    for c, (kind, name, cols, sym) in enumerate(groups):
        at, ac = axes[0, c], axes[1, c]
        for k, j in enumerate(cols):
            at.plot(plan.t, plan.torque[:, j], color=_COLORS[k], lw=1.5, label=f"{sym}{k + 1}")
            ac.plot(plan.t, cur[:, j], color=_COLORS[k], lw=1.5, label=f"{sym}{k + 1}")
        at.set_title(name, fontsize=10, loc="left")
        at.set_ylabel("torque τ (N·m)")
        ac.set_ylabel("current i (A)")
        if limits is not None:
            _limit_lines(ac, limits[kind])
            lim = max([*limits[kind]["peak"], 0.0])
            peak = float(np.nanmax(np.abs(cur[:, list(cols)]))) if plan.n_samples else 0.0
            top = 1.15 * max(lim, peak)
            ac.set_ylim(-top, top)
        for ax in (at, ac):
            ax.grid(True, alpha=0.3)
            ax.axhline(0.0, color="0.8", lw=0.8, zorder=0)
        _finish_time_axis(ac, plan)
    _legend_outside(axes[0, -1])
    _legend_outside(axes[1, -1])
    part = "mechanism + rotor" if total else "mechanism part"
    _title(fig, plan, f"Torques and currents ({part})", title)
    fig.tight_layout()
    return fig


def _configuration(plan: PlanArrays, chains: list[dict[str, Any]], k: int):
    """Points (m) of the machine at sample k: per chain (guide ends, A, B, C)."""
    x, y, a = plan.pose[k]
    rot = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    out = []
    for i, c in enumerate(chains):
        g = np.asarray(c["guide_center"], dtype=float)
        u = np.array([np.cos(c["guide_angle"]), np.sin(c["guide_angle"])])
        ends = (g + c["zeta_min"] * u, g + c["zeta_max"] * u)
        A = g + plan.zeta[k, i] * u
        th = plan.theta[k, i]
        B = A + c["l2"] * np.array([np.cos(th), np.sin(th)])
        C = np.array([x, y]) + rot @ np.asarray(c["platform_anchor"], dtype=float)
        out.append((ends, A, B, C))
    return out


def snapshots(
    plan: PlanArrays,
    robot: Any,
    times: Sequence[float] | None = None,
    *,
    title: str | None = None,
    path: bool = True,
):
    """The manipulator drawn at the chosen times (s; default: start, middle, end), one panel each,
    like the paper's Fig. 3: guides with their travel (grey), carriages Aᵢ (squares), links AᵢBᵢ
    and BᵢCᵢ, the platform triangle C1C2C3, and the platform centroid's path over the task
    (dotted). Axes in mm, equal scale. Unreachable samples (NaN angles) draw no links."""
    plt = _plt()
    chains = _robot_dict(robot)["chains"]
    if times is None:
        T = float(plan.t[-1]) if plan.n_samples else 0.0
        times = [0.0, T / 2, T]
    ks = [int(np.argmin(np.abs(plan.t - t))) for t in times]
    fig, axes = plt.subplots(
        1, len(ks), figsize=(3.6 * len(ks) + 0.4, 4.3), squeeze=False, layout="constrained"
    )
    # one frame for every panel: all guides, joints and the platform path, with a margin
    pts = [plan.pose[:, :2]]
    for k in ks:
        for ends, A, B, C in _configuration(plan, chains, k):
            pts.append(np.array([*ends, A, B, C]))
    allp = np.vstack([p for p in pts if p.size]) * 1e3
    allp = allp[np.all(np.isfinite(allp), axis=1)]
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    pad = 0.06 * float(np.max(hi - lo))
    mm = 1e3
    for ax, k in zip(axes[0], ks):
        conf = _configuration(plan, chains, k)
        for i, (ends, A, B, C) in enumerate(conf):
            e = np.array(ends) * mm
            ax.plot(e[:, 0], e[:, 1], color="0.75", lw=5, solid_capstyle="butt", zorder=1)
            if np.all(np.isfinite(B)):
                ax.plot([A[0] * mm, B[0] * mm, C[0] * mm], [A[1] * mm, B[1] * mm, C[1] * mm], color=_COLORS[i], lw=2, zorder=3)
                ax.plot(B[0] * mm, B[1] * mm, "o", color=_COLORS[i], ms=4, mfc="white", zorder=4)
            ax.plot(A[0] * mm, A[1] * mm, "s", color=_COLORS[i], ms=7, zorder=4, label=f"chain {i + 1}")
        tri = np.array([c[3] for c in conf] + [conf[0][3]]) * mm
        ax.fill(tri[:-1, 0], tri[:-1, 1], color="0.2", alpha=0.25, zorder=2)
        ax.plot(tri[:, 0], tri[:, 1], color="0.2", lw=1.5, zorder=3)
        if path:
            ax.plot(plan.pose[:, 0] * mm, plan.pose[:, 1] * mm, color="k", ls=":", lw=1.0, zorder=2)
        ax.plot(plan.pose[k, 0] * mm, plan.pose[k, 1] * mm, "+", color="k", ms=8, zorder=5)
        ax.set_xlim(lo[0] - pad, hi[0] + pad)
        ax.set_ylim(lo[1] - pad, hi[1] + pad)
        ax.set_aspect("equal", adjustable="box")
        ax.set_title(f"t = {plan.t[k]:.3f} s", fontsize=10)
        ax.set_xlabel("x (mm)")
        ax.grid(True, alpha=0.25)
    for ax in axes[0]:
        ax.set_ylabel("y (mm)")
    handles, labels = axes[0, 0].get_legend_handles_labels()
    handles.append(plt.Line2D([], [], color="0.75", lw=5))
    labels.append("guide (carriage travel)")
    handles.append(plt.Line2D([], [], color="k", ls=":", lw=1))
    labels.append("platform path")
    fig.legend(handles, labels, loc="outside lower center", ncol=5, fontsize=8, frameon=False)
    _title(fig, plan, "Configurations", title)
    return fig


def comparison_table(plans: Mapping[str, PlanArrays]):
    """One row per plan: feasible, cost φ, the means φ1..φ5 and φ6, worst κ(A′), peak current per
    input (A, ``summary.max_current``: mechanism + rotor unless ``current_check`` says otherwise), the largest of them, solver status, evaluations and wall time —
    the numbers behind the paper's comparison, as a pandas DataFrame indexed by name."""
    import pandas as pd

    rows = []
    for name, p in plans.items():
        row: dict[str, Any] = {"strategy": p.strategy, "feasible": p.feasible, "cost": p.cost}
        for k in range(1, 6):
            row[f"phi{k} mean"] = p.summary.get(f"phi{k}", float("nan"))
        row["phi6 [N*m]"] = p.phi6
        row["max cond A'"] = p.max_cond_a
        mc = np.full(6, np.nan)
        mc[: p.n_inputs] = p.max_current
        for n, v in zip(("theta1", "theta2", "theta3", "zeta1", "zeta2", "zeta3"), mc):
            row[f"peak |i| {n} [A]"] = v
        row["peak |i| [A]"] = float(np.nanmax(mc)) if np.isfinite(mc).any() else float("nan")
        row["solver"] = p.solver.get("status")
        row["evaluations"] = p.solver.get("evaluations")
        row["wall time [s]"] = p.solver.get("wall_time_s")
        rows.append((name, row))
    return pd.DataFrame([r for _, r in rows], index=pd.Index([n for n, _ in rows], name="plan"))


def compare(plans: Mapping[str, PlanArrays], robot: Any | None = None, *, title: str | None = None):
    """The strategies side by side: carriage motion ζ(t) of each plan (top), peak current per
    motor against the drive limits of ``robot`` (bottom left), and the task means φ̄1..φ̄5, each
    divided by its largest magnitude over the plans so that they share one axis (bottom right).
    Returns ``(figure, comparison_table(plans))``: the table has the exact numbers."""
    plt = _plt()
    table = comparison_table(plans)
    fig = plt.figure(figsize=(11, 7.6), layout="constrained")
    gs = fig.add_gridspec(2, 2, height_ratios=[1.1, 1])
    az = fig.add_subplot(gs[0, :])
    ab = fig.add_subplot(gs[1, 0])
    am = fig.add_subplot(gs[1, 1])
    styles = ("-", "--", ":")
    for name, p in plans.items():
        color = _STRATEGY_COLORS.get(p.strategy, None)
        for i in range(3):
            az.plot(p.t, 1e3 * p.zeta[:, i], color=color, ls=styles[i], lw=1.6, label=f"{name} ζ{i + 1}")
    az.set_ylabel("carriage position ζ (mm)")
    az.set_xlabel("time t (s)")
    az.grid(True, alpha=0.3)
    _legend_outside(az, ncol=1)
    az.set_title("Carriage motion (ζ1 solid, ζ2 dashed, ζ3 dotted)", fontsize=10, loc="left")
    # peak currents; bars above the axis top are clipped and labelled with their value
    names = ("θ1", "θ2", "θ3", "ζ1", "ζ2", "ζ3")
    x = np.arange(6)
    width = 0.8 / max(1, len(plans))
    top = None
    if robot is not None:
        lim = drive_limits(robot)
        cont = max(lim["revolute"]["continuous"] + lim["prismatic"]["continuous"])
        peak = max(lim["revolute"]["peak"] + lim["prismatic"]["peak"])
        top = 1.3 * peak
        for v, color, text in ((cont, "0.35", "cont."), (peak, "tab:red", "peak")):
            ab.axhline(v, color=color, ls="--", lw=1.1)
            # labelled outside the axes, on the right, so no bar hides the text
            ab.annotate(f"{text}\n{v:g} A", (1.01, v), xycoords=("axes fraction", "data"), color=color,
                        fontsize=8, va="center", ha="left")
        ab.set_ylim(0, top)
    handles = []
    for k, (name, p) in enumerate(plans.items()):
        mc = np.full(6, np.nan)
        mc[: p.n_inputs] = p.max_current
        xs = x + (k - (len(plans) - 1) / 2) * width
        handles.append(ab.bar(xs, mc, width, color=_STRATEGY_COLORS.get(p.strategy), label=name))
        if top is not None:
            for xi, v in zip(xs, mc):
                if np.isfinite(v) and v > top:
                    ab.text(xi, 0.97 * top, f"{v:.0f}", rotation=90, ha="center", va="top", fontsize=7, color="white")
    ab.set_xticks(x, names)
    ab.set_xlabel("motor")
    ab.set_ylabel("peak |current| (A)")
    ab.grid(True, axis="y", alpha=0.3)
    ab.set_title("Peak motor current (as checked: mechanism + rotor by default)", fontsize=10, loc="left")
    # metric means, each divided by the largest |mean| over the plans (so they share an axis)
    keys = [f"phi{k} mean" for k in range(1, 6)]
    vals = table[keys].to_numpy(dtype=float)
    finite = np.where(np.isfinite(vals), vals, np.nan)
    scale = np.nanmax(np.abs(finite), axis=0) if np.isfinite(finite).any() else np.ones(5)
    scale[~np.isfinite(scale) | (scale == 0)] = 1.0
    xm = np.arange(5)
    for k, (name, p) in enumerate(plans.items()):
        v = vals[k] / scale
        xs = xm + (k - (len(plans) - 1) / 2) * width
        am.bar(xs, np.where(np.isfinite(v), v, 0.0), width, color=_STRATEGY_COLORS.get(p.strategy), label=name)
        for xi, vi in zip(xs, v):
            if not np.isfinite(vi):
                am.text(xi, 0.03, "−∞", ha="center", va="bottom", fontsize=9, color="0.25")
    am.axhline(0, color="0.3", lw=0.8)
    am.set_xticks(xm, [f"φ̄{k}" for k in range(1, 6)])
    am.set_ylabel("task mean / max |mean| (–)")
    am.set_ylim(-1.15, 1.15)
    am.grid(True, axis="y", alpha=0.3)
    am.set_title("Metric means, normalised (higher is better)", fontsize=10, loc="left")
    fig.legend(handles=handles, loc="outside lower center", ncol=len(handles), fontsize=9, frameon=False)
    fig.suptitle(title or "Strategies compared", fontsize=11)
    return fig, table


def current_overlay(record: Any, predictions: Mapping[str, PlanArrays], *, title: str | None = None):
    """Measured motor current of an execution record (an :class:`~redres_lab.ExecutionArrays`)
    against the current each plan predicts for that motion (mechanism + rotor + friction), one
    panel per input: the figure that shows what calibration (``Redres.identify``, MODEL.md §11)
    changed, e.g. ``{"nominal robot": plan, "calibrated robot": plan_again}``. Each panel's
    legend gives the RMS of measured − predicted (A) over the plan's span."""
    plt = _plt()
    fig, axes = plt.subplots(2, 3, figsize=(13, 6.2), sharex=True, squeeze=False)
    styles = ("tab:red", "tab:blue", "tab:green", "tab:purple")
    for j, name in enumerate(("θ1", "θ2", "θ3", "ζ1", "ζ2", "ζ3")):
        ax = axes[j // 3, j % 3]
        d = record.drives.get(name)
        if d is None or d.current is None:
            ax.set_visible(False)
            continue
        ax.plot(d.t, d.current, color="0.55", lw=0.8, label="measured")
        for c, (label, p) in zip(styles, predictions.items()):
            if p.n_inputs <= j:
                continue
            pred = p.current_total[:, j]
            inside = (d.t >= p.t[0]) & (d.t <= p.t[-1])
            at = np.interp(d.t[inside], p.t, pred)
            rms = float(np.sqrt(np.mean((d.current[inside] - at) ** 2))) if inside.any() else float("nan")
            ax.plot(p.t, pred, color=c, lw=1.4, label=f"{label} (RMS {rms:.3f} A)")
        ax.set_title(f"input {j + 1} ({name})", fontsize=10, loc="left")
        ax.set_ylabel("current i (A)")
        ax.grid(True, alpha=0.3)
        ax.legend(**_LEGEND)
        if j >= 3:
            ax.set_xlabel("time t (s)")
    fig.suptitle(title or "Predicted vs measured motor current", fontsize=11)
    fig.tight_layout()
    return fig
