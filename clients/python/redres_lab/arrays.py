"""A plan as numpy arrays (the shapes of INTERFACE.md, "Result (a plan)")."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

# Per-sample fields: (name, columns or None for "whatever the plan has").
_ROWS = {
    "pose": 3,
    "pose_dot": 3,
    "pose_ddot": 3,
    "theta": 3,
    "theta_dot": 3,
    "theta_ddot": 3,
    "zeta": 3,
    "zeta_dot": 3,
    "zeta_ddot": 3,
    "beta": 3,
    "torque": None,
    "current": None,
    "current_rotor": None,
}

# Scalars whose JSON null means −∞ (a cost or a mean that diverged), not "undefined".
_NULL_IS_MINUS_INF = {"cost", "phi1", "phi2", "phi3", "phi4", "phi5"}

#: Input names in plan column order: θ1..θ3 (revolute), ζ1..ζ3 (prismatic carriages).
INPUT_NAMES = ("θ1", "θ2", "θ3", "ζ1", "ζ2", "ζ3")


def _scalar(name: str, v: Any) -> float:
    if v is None:
        return float("-inf") if name in _NULL_IS_MINUS_INF else float("nan")
    return float(v)


def _matrix(v: Any, cols: int | None) -> np.ndarray:
    """[N+1][k] JSON rows → float array (N+1, k); null → NaN."""
    a = np.asarray(v if v is not None else [], dtype=float)
    if a.ndim == 1 and a.size == 0:
        a = a.reshape(0, cols or 0)
    return a


@dataclass
class PlanArrays:
    """A plan with every per-sample field as a float ``numpy`` array (JSON ``null`` → NaN).

    Shapes: ``t`` (N+1,); ``pose``, ``theta``, ``zeta``, their derivatives and ``beta`` (N+1, 3);
    ``torque``, ``current``, ``current_rotor`` (N+1, n) with n = 6 (θ1..θ3, ζ1..ζ3) or 3 for
    ``non_redundant``. ``metrics`` maps each trace name (``phi1``..``phi5``, ``cond_j``, ``det_a``)
    to an (N+1,) array; ``summary`` holds the task aggregates (``max_current`` and ``rms_current``
    as (n,) arrays, ``max_cond_a`` and the means as floats). ``raw`` is the plan JSON as received,
    ``model`` the generated typed model (``redres_client.models.Plan``) when it could be built.
    """

    strategy: str
    feasible: bool
    violations: list[dict[str, Any]]
    sample_period: float
    t: np.ndarray
    pose: np.ndarray
    pose_dot: np.ndarray
    pose_ddot: np.ndarray
    theta: np.ndarray
    theta_dot: np.ndarray
    theta_ddot: np.ndarray
    zeta: np.ndarray
    zeta_dot: np.ndarray
    zeta_ddot: np.ndarray
    beta: np.ndarray
    torque: np.ndarray
    current: np.ndarray
    current_rotor: np.ndarray
    metrics: dict[str, np.ndarray]
    summary: dict[str, Any]
    phi6: float
    cost: float
    solver: dict[str, Any]
    reference_zeta: np.ndarray | None = None
    robot_name: str | None = None
    task_name: str | None = None
    raw: dict[str, Any] = field(default_factory=dict, repr=False)
    model: Any = field(default=None, repr=False)

    @classmethod
    def from_json(cls, d: dict[str, Any], model: Any = None) -> PlanArrays:
        rows = {k: _matrix(d.get(k), c) for k, c in _ROWS.items()}
        summary: dict[str, Any] = {}
        for k, v in (d.get("summary") or {}).items():
            summary[k] = np.asarray(v, dtype=float) if isinstance(v, list) else _scalar(k, v)
        ref = d.get("reference_zeta")
        return cls(
            strategy=d.get("strategy", ""),
            feasible=bool(d.get("feasible")),
            violations=list(d.get("violations") or []),
            sample_period=_scalar("sample_period", d.get("sample_period")),
            t=np.asarray(d.get("t") or [], dtype=float),
            metrics={k: np.asarray(v, dtype=float) for k, v in (d.get("metrics") or {}).items()},
            summary=summary,
            phi6=_scalar("phi6", d.get("phi6")),
            cost=_scalar("cost", d.get("cost")),
            solver=dict(d.get("solver") or {}),
            reference_zeta=None if ref is None else _matrix(ref, 3),
            robot_name=d.get("robot_name"),
            task_name=d.get("task_name"),
            raw=d,
            model=model,
            **rows,
        )

    @property
    def n_samples(self) -> int:
        """N+1."""
        return int(self.t.shape[0])

    @property
    def n_inputs(self) -> int:
        """Actuated inputs: 6 (θ1..θ3, ζ1..ζ3), or 3 for ``non_redundant``."""
        return int(self.current.shape[1]) if self.current.ndim == 2 else 0

    @property
    def input_names(self) -> tuple[str, ...]:
        return INPUT_NAMES[: self.n_inputs]

    @property
    def current_total(self) -> np.ndarray:
        """Mechanism + rotor-inertia current (A), (N+1, n): what the drive supplies."""
        return self.current + self.current_rotor

    @property
    def max_current(self) -> np.ndarray:
        """Largest |current| (mechanism + rotor) per input over the task (A), (n,)."""
        if "max_current" in self.summary:
            return np.asarray(self.summary["max_current"], dtype=float)
        return np.nanmax(np.abs(self.current_total), axis=0)

    @property
    def max_cond_a(self) -> float:
        """Worst κ(A′) over the task."""
        return float(self.summary.get("max_cond_a", float("nan")))
