"""A plan as numpy arrays, and as a pandas DataFrame (the shapes of ``service/docs/INTERFACE.md``,
"Result: a plan"; the quantities of ``model/docs/MODEL.md``).

Why it exists: a plan arrives as JSON lists; a lab works with arrays (numpy), tables (pandas) and
a quick look in Jupyter (``_repr_html_``). Input names have a Greek form (``"ζ1"``, as the paper
writes them) and an ASCII alias (``"zeta1"``), accepted wherever a name is looked up.
"""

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
    "current_friction": None,
}

# Scalars whose JSON null means −∞ (a cost or a mean that diverged), not "undefined".
_NULL_IS_MINUS_INF = {"cost", "phi1", "phi2", "phi3", "phi4", "phi5"}

#: Input names in plan column order: θ1..θ3 (revolute), ζ1..ζ3 (prismatic carriages).
INPUT_NAMES = ("θ1", "θ2", "θ3", "ζ1", "ζ2", "ζ3")
#: The same names in ASCII (CSV columns, DataFrame columns, keyboard-friendly lookups).
ASCII_INPUT_NAMES = ("theta1", "theta2", "theta3", "zeta1", "zeta2", "zeta3")

_GREEK = {"theta": "θ", "zeta": "ζ", "beta": "β", "phi": "φ", "kappa": "κ", "alpha": "α"}


def greek(name: str) -> str:
    """``"zeta1"`` → ``"ζ1"``, ``"theta2"`` → ``"θ2"``; any other name is returned unchanged."""
    for ascii_, g in _GREEK.items():
        if name.startswith(ascii_) and name[len(ascii_) :].isdigit():
            return g + name[len(ascii_) :]
    return name


def ascii_name(name: str) -> str:
    """``"ζ1"`` → ``"zeta1"``; the inverse of :func:`greek`."""
    for ascii_, g in _GREEK.items():
        if name.startswith(g):
            return ascii_ + name[len(g) :]
    return name


class AliasDict(dict):
    """A dict keyed by Greek input names (``"ζ1"``) that also accepts the ASCII alias
    (``"zeta1"``) for lookups: ``d["zeta1"] is d["ζ1"]``."""

    def __getitem__(self, key):
        if not dict.__contains__(self, key) and isinstance(key, str):
            key = greek(key)
        return dict.__getitem__(self, key)

    def __contains__(self, key) -> bool:
        return dict.__contains__(self, key) or (isinstance(key, str) and dict.__contains__(self, greek(key)))

    def get(self, key, default=None):
        return self[key] if key in self else default


#: Units of the per-sample quantities (SI), as in the CSV header of ``redres plan --format csv``.
#: ``SI`` marks a metric whose terms mix dimensions (model/docs/MODEL.md §5).
METRIC_UNITS = {
    "phi1": "1",
    "phi2": "SI",
    "phi3": "1/m",
    "phi4": "1/m",
    "phi5": "SI",
    "cond_j": "1",
    "det_a": "m^4",
}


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
    ``torque``, ``current``, ``current_rotor`` and ``current_friction`` (N+1, n; the last (0, 0)
    where the plan has no friction) with n = 6 (θ1..θ3, ζ1..ζ3) or 3 for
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
    current_friction: np.ndarray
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
        """Mechanism + rotor-inertia + friction current (A), (N+1, n): what the drive supplies
        (friction where the robot has it, MODEL.md §4)."""
        total = self.current + self.current_rotor
        if self.current_friction.shape == total.shape:
            total = total + self.current_friction
        return total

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

    @property
    def ascii_input_names(self) -> tuple[str, ...]:
        return ASCII_INPUT_NAMES[: self.n_inputs]

    def input(self, name: str) -> np.ndarray:
        """The position trace of one input, (N+1,): ``"θ1"``/``"theta1"`` (rad) …
        ``"ζ3"``/``"zeta3"`` (m)."""
        j = self._input_index(name)
        return self.theta[:, j] if j < 3 else self.zeta[:, j - 3]

    def _input_index(self, name: str) -> int:
        g = greek(name)
        if g not in INPUT_NAMES:
            raise KeyError(f"unknown input {name!r}; expected one of {', '.join(INPUT_NAMES + ASCII_INPUT_NAMES)}")
        return INPUT_NAMES.index(g)

    def __getitem__(self, name: str) -> np.ndarray:
        """``plan["zeta1"]`` (or ``plan["ζ1"]``): an input's position trace; ``plan["phi1"]`` or
        ``plan["φ1"]``, ``"cond_j"``, ``"det_a"``: a metric trace."""
        key = ascii_name(name)
        if key in self.metrics:
            return self.metrics[key]
        return self.input(name)

    # -- tables -----------------------------------------------------------------------------------
    def columns(self) -> list[tuple[str, str, np.ndarray]]:
        """Every per-sample quantity as (ASCII name, unit, (N+1,) array), in the column order of
        ``redres plan --format csv``."""
        out: list[tuple[str, str, np.ndarray]] = [("t", "s", self.t)]

        def three(names, units, a):
            for i, (n, u) in enumerate(zip(names, units)):
                out.append((n, u, a[:, i] if a.size else np.full(self.n_samples, np.nan)))

        three(("x", "y", "alpha"), ("m", "m", "rad"), self.pose)
        three(("x_dot", "y_dot", "alpha_dot"), ("m/s", "m/s", "rad/s"), self.pose_dot)
        three(("x_ddot", "y_ddot", "alpha_ddot"), ("m/s^2", "m/s^2", "rad/s^2"), self.pose_ddot)
        for base, a, ad, add, units in (
            ("theta", self.theta, self.theta_dot, self.theta_ddot, ("rad", "rad/s", "rad/s^2")),
            ("zeta", self.zeta, self.zeta_dot, self.zeta_ddot, ("m", "m/s", "m/s^2")),
        ):
            for suffix, arr, unit in zip(("", "_dot", "_ddot"), (a, ad, add), units):
                three([f"{base}{i}{suffix}" for i in (1, 2, 3)], [unit] * 3, arr)
        three(("beta1", "beta2", "beta3"), ("rad",) * 3, self.beta)
        if self.reference_zeta is not None:
            three(("reference_zeta1", "reference_zeta2", "reference_zeta3"), ("m",) * 3, self.reference_zeta)
        for what, unit, a in (
            ("torque", "N*m", self.torque),
            ("current", "A", self.current),
            ("current_rotor", "A", self.current_rotor),
        ):
            for j, n in enumerate(self.ascii_input_names):
                out.append((f"{what}_{n}", unit, a[:, j]))
        for k, unit in METRIC_UNITS.items():
            if k in self.metrics:
                out.append((k, unit, self.metrics[k]))
        return out

    def to_dataframe(self, format: str = "wide"):
        """The plan as a pandas DataFrame (``pip install 'redres-client[pandas]'``).

        - ``"wide"``: one row per sample (index ``sample``), one column per quantity, units in the
          column names — ``"t [s]"``, ``"zeta1 [m]"``, ``"current_theta2 [A]"`` — exactly the
          columns of ``redres plan --format csv``;
        - ``"long"`` (tidy): one row per sample and quantity, columns ``sample``, ``t [s]``,
          ``quantity`` (``"zeta1"``), ``unit`` (``"m"``) and ``value``.

        Undefined values (an unreachable sample) are NaN.
        """
        import pandas as pd

        cols = self.columns()
        if format == "wide":
            df = pd.DataFrame({f"{n} [{u}]": np.asarray(a, dtype=float) for n, u, a in cols})
            df.index = pd.RangeIndex(self.n_samples, name="sample")
            return df
        if format == "long":
            n = self.n_samples
            parts = [
                pd.DataFrame(
                    {
                        "sample": np.arange(n),
                        "t [s]": self.t,
                        "quantity": name,
                        "unit": unit,
                        "value": np.asarray(a, dtype=float),
                    }
                )
                for name, unit, a in cols[1:]
            ]
            return pd.concat(parts, ignore_index=True)
        raise ValueError(f"format must be 'wide' or 'long', got {format!r}")

    def summary_table(self):
        """Per input (rows θ1..ζ3): peak and RMS current (A, the plan's summary: the current its
        ``current_check`` selects, mechanism + rotor by default), peak |torque|
        (N·m) and the travel of the input over the task (rad or m), as a pandas DataFrame."""
        import pandas as pd

        rms = np.asarray(self.summary.get("rms_current", [np.nan] * self.n_inputs), dtype=float)
        travel = [float(np.nanmax(self.input(n)) - np.nanmin(self.input(n))) for n in self.input_names]
        return pd.DataFrame(
            {
                "peak |current| [A]": self.max_current,
                "rms current [A]": rms,
                "peak |torque| [N*m]": np.nanmax(np.abs(self.torque), axis=0) if self.torque.size else np.nan,
                "travel [rad or m]": travel,
            },
            index=pd.Index(self.input_names, name="input"),
        )

    def _repr_html_(self) -> str:
        """A short card for Jupyter: strategy, feasibility, cost, solver, metric means and the
        per-input peaks (the full data: :meth:`to_dataframe`)."""
        import html

        def f(v, spec=".4g"):
            if v is None or (isinstance(v, float) and np.isnan(v)):
                return "–"
            if v == float("-inf"):
                return "−∞"
            return format(v, spec)

        st = self.solver.get("status", "")
        ok = "yes" if self.feasible else f"<b style='color:#b00'>no</b> ({len(self.violations)} violations)"
        means = " ".join(f"φ{k}&nbsp;{f(self.summary.get(f'phi{k}'))}" for k in range(1, 7))
        head = "".join(f"<th>{n}</th>" for n in self.input_names)
        cells = "".join(f"<td>{f(float(c), '.3f')}</td>" for c in self.max_current)
        viol = "".join(f"<li>{html.escape(v.get('message', v.get('kind', '')))}</li>" for v in self.violations[:5])
        return (
            "<div class='redres-plan'>"
            f"<b>plan</b> {html.escape(self.strategy)} · {html.escape(self.task_name or '')} · "
            f"{self.n_samples} samples, Δt = {f(self.sample_period)} s<br>"
            f"feasible: {ok} · cost φ = {f(self.cost)} · solver: {html.escape(str(st))}, "
            f"{self.solver.get('evaluations', '')} evaluations, {f(self.solver.get('wall_time_s'), '.2f')} s<br>"
            f"means: {means} · max κ(A′) = {f(self.max_cond_a)}"
            f"<table><tr><th>input</th>{head}</tr><tr><th>peak |i| (A)</th>{cells}</tr></table>"
            + (f"<ul>{viol}</ul>" if viol else "")
            + "</div>"
        )
