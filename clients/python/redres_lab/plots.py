"""Figures of a plan (matplotlib, imported lazily: ``pip install redres-client[plot]``)."""

from __future__ import annotations

from typing import Any

import numpy as np

from .arrays import PlanArrays

_COLORS = ("tab:blue", "tab:orange", "tab:green")


def drive_limits(robot: Any) -> dict[str, dict[str, list[float]]]:
    """Current limits per drive kind from a robot (typed ``RobotSpec`` or its JSON dict):
    ``{"revolute": {"continuous": [...], "peak": [...]}, "prismatic": {...}}``, one value per chain."""
    d = robot.to_dict() if hasattr(robot, "to_dict") else robot
    out: dict[str, dict[str, list[float]]] = {}
    for kind in ("revolute", "prismatic"):
        acts = [c.get(f"{kind}_actuator") or {} for c in d.get("chains", [])]
        out[kind] = {
            "continuous": [float(a["current_continuous"]) for a in acts if a.get("current_continuous") is not None],
            "peak": [float(a["current_peak"]) for a in acts if a.get("current_peak") is not None],
        }
    return out


def _limit_lines(ax, limits: dict[str, list[float]]) -> None:
    styles = {"continuous": ("0.35", "--", "continuous limit"), "peak": ("tab:red", "--", "peak limit")}
    for which, values in limits.items():
        color, ls, label = styles[which]
        for i, v in enumerate(sorted(set(values))):
            lab = f"±{label} ({v:g} A)" if i == 0 else None
            ax.axhline(v, color=color, ls=ls, lw=1.2, label=lab)
            ax.axhline(-v, color=color, ls=ls, lw=1.2)


def plot_currents(plan: PlanArrays, robot: Any | None = None, *, title: str | None = None, total: bool = True):
    """Motor currents against time, like Figs. 4–5 of da Silva & Santos (2019): revolute motors
    (θ1..θ3) and prismatic motors (ζ1..ζ3) in separate panels, with the drives' ±continuous and
    ±peak current limits as dashed lines. ``total`` plots mechanism + rotor-inertia current (what
    the drive supplies; the default check), else the mechanism part only (the paper's model).
    Returns the figure."""
    import matplotlib.pyplot as plt

    current = plan.current_total if total else plan.current
    limits = drive_limits(robot) if robot is not None else None
    n = plan.n_inputs
    kinds = [("revolute", "Revolute motors", range(0, min(3, n)), "θ")]
    if n > 3:
        kinds.append(("prismatic", "Prismatic motors (carriages)", range(3, n), "ζ"))
    fig, axes = plt.subplots(len(kinds), 1, figsize=(8, 3.3 * len(kinds)), sharex=True, squeeze=False)
    for ax, (kind, name, cols, sym) in zip(axes[:, 0], kinds):
        for k, j in enumerate(cols):
            ax.plot(plan.t, current[:, j], color=_COLORS[k % 3], lw=1.6, label=f"{sym}{k + 1}")
        if limits is not None:
            _limit_lines(ax, limits[kind])
            lim = max([*limits[kind]["peak"], *limits[kind]["continuous"], 0.0])
            peak = float(np.nanmax(np.abs(current[:, list(cols)]))) if plan.n_samples else 0.0
            top = 1.15 * max(lim, min(peak, 2 * lim) if lim > 0 else peak)
            if top > 0:
                ax.set_ylim(-top, top)
        ax.axhline(0.0, color="0.8", lw=0.8, zorder=0)
        ax.set_ylabel("current (A)")
        ax.set_title(name, fontsize=10, loc="left")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize=8, ncol=2, framealpha=0.9)
    axes[-1, 0].set_xlabel("time (s)")
    if plan.n_samples:
        axes[-1, 0].set_xlim(plan.t[0], plan.t[-1])
    part = "mechanism + rotor inertia" if total else "mechanism part"
    fig.suptitle(title or f"Predicted motor currents ({part}): {plan.strategy}", fontsize=11)
    fig.tight_layout()
    return fig
