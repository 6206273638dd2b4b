from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, Self, TypeVar, cast

from attrs import define as _attrs_define
from attrs import field as _attrs_field

from ..types import UNSET, Unset

if TYPE_CHECKING:
    from ..models.metric_summary import MetricSummary
    from ..models.metric_traces import MetricTraces
    from ..models.solver_report import SolverReport
    from ..models.violation import Violation


T = TypeVar("T", bound="Plan")


@_attrs_define
class Plan:
    """A plan: the carriage trajectory chosen by a strategy (or given), everything it implies, and
    how it was found. Shapes: N+1 samples; n = 6 inputs (θ₁..θ₃, ζ₁..ζ₃) or 3 for `non_redundant`.

        Attributes:
            strategy (str): `non_redundant`, `direct_global`, `local`, `two_stage`, or `evaluation`.
            feasible (bool): No sample unreachable or singular, and every limit respected.
            violations (list[Violation]): Why not feasible (empty when feasible).
            sample_period (float): Sample period Δt (s).
            t (list[float]): Sample times (s), `[N+1]`.
            pose (list[list[float]]): Platform pose [x (m), y (m), α (rad)], `[N+1][3]`.
            pose_dot (list[list[float]]): Platform velocity [ẋ, ẏ, α̇], `[N+1][3]`.
            pose_ddot (list[list[float]]): Platform acceleration [ẍ, ÿ, α̈], `[N+1][3]`.
            theta (list[list[float | None]]): Active revolute angles θ (rad), `[N+1][3]`; null at unreachable samples.
            theta_dot (list[list[float | None]]): θ̇ (rad/s), `[N+1][3]`.
            theta_ddot (list[list[float | None]]): θ̈ (rad/s²), `[N+1][3]`.
            zeta (list[list[float]]): Carriage positions ζ (m), `[N+1][3]`; the locked values for `non_redundant`.
            zeta_dot (list[list[float]]): ζ̇ (m/s), `[N+1][3]`.
            zeta_ddot (list[list[float]]): ζ̈ (m/s²), `[N+1][3]`.
            beta (list[list[float | None]]): Passive absolute angles β of link 2 (rad), `[N+1][3]`.
            metrics (MetricTraces): Per-sample metric traces (model/docs/MODEL.md §5), one value per sample; `null` where
                undefined.
            summary (MetricSummary): The task-level aggregates that enter the cost (model/docs/MODEL.md §5): means of
                φ1..φ5, and φ6.
            phi6 (float | None): φ6 = −max |τ| over the task (N·m); null when undefined.
            cost (float | None): Weighted cost φ = Σ c_k φ_k (model/docs/MODEL.md §5); null (−∞) when a sample is singular
                or unreachable.
            torque (list[list[float | None]]): Actuator torques τ = T·τ_g (N·m), `[N+1][n]`.
            current (list[list[float | None]]): Predicted motor currents, mechanism part (A), `[N+1][n]`.
            current_rotor (list[list[float | None]]): Predicted motor currents, rotor-inertia part (A), `[N+1][n]`.
            solver (SolverReport): Solver report carried by every plan.
            robot_name (None | str | Unset): The robot's `name`, echoed.
            task_name (None | str | Unset): The task's `name`, echoed.
            current_friction (list[list[float | None]] | None | Unset): Predicted friction currents coulomb·tanh(q̇/v_s) +
                viscous·q̇ (A), `[N+1][n]`
                (model/docs/MODEL.md §4); present when the robot has friction and
                `settings.include_friction`. The checked current of a sample is `current` (+
                `current_rotor` where `current_check` is `total`) + `current_friction`.
            reference_zeta (list[list[float]] | None | Unset): Two-stage only: the stage-1 reference ζᴿ (m), `[N+1][3]`.
    """

    strategy: str
    feasible: bool
    violations: list[Violation]
    sample_period: float
    t: list[float]
    pose: list[list[float]]
    pose_dot: list[list[float]]
    pose_ddot: list[list[float]]
    theta: list[list[float | None]]
    theta_dot: list[list[float | None]]
    theta_ddot: list[list[float | None]]
    zeta: list[list[float]]
    zeta_dot: list[list[float]]
    zeta_ddot: list[list[float]]
    beta: list[list[float | None]]
    metrics: MetricTraces
    summary: MetricSummary
    phi6: float | None
    cost: float | None
    torque: list[list[float | None]]
    current: list[list[float | None]]
    current_rotor: list[list[float | None]]
    solver: SolverReport
    robot_name: None | str | Unset = UNSET
    task_name: None | str | Unset = UNSET
    current_friction: list[list[float | None]] | None | Unset = UNSET
    reference_zeta: list[list[float]] | None | Unset = UNSET
    additional_properties: dict[str, Any] = _attrs_field(init=False, factory=dict)

    def to_dict(self) -> dict[str, Any]:
        strategy = self.strategy

        feasible = self.feasible

        violations = []
        for violations_item_data in self.violations:
            violations_item = violations_item_data.to_dict()
            violations.append(violations_item)

        sample_period = self.sample_period

        t = self.t

        pose = []
        for pose_item_data in self.pose:
            pose_item = pose_item_data

            pose.append(pose_item)

        pose_dot = []
        for pose_dot_item_data in self.pose_dot:
            pose_dot_item = pose_dot_item_data

            pose_dot.append(pose_dot_item)

        pose_ddot = []
        for pose_ddot_item_data in self.pose_ddot:
            pose_ddot_item = pose_ddot_item_data

            pose_ddot.append(pose_ddot_item)

        theta = []
        for theta_item_data in self.theta:
            theta_item = []
            for theta_item_item_data in theta_item_data:
                theta_item_item: float | None
                theta_item_item = theta_item_item_data
                theta_item.append(theta_item_item)

            theta.append(theta_item)

        theta_dot = []
        for theta_dot_item_data in self.theta_dot:
            theta_dot_item = []
            for theta_dot_item_item_data in theta_dot_item_data:
                theta_dot_item_item: float | None
                theta_dot_item_item = theta_dot_item_item_data
                theta_dot_item.append(theta_dot_item_item)

            theta_dot.append(theta_dot_item)

        theta_ddot = []
        for theta_ddot_item_data in self.theta_ddot:
            theta_ddot_item = []
            for theta_ddot_item_item_data in theta_ddot_item_data:
                theta_ddot_item_item: float | None
                theta_ddot_item_item = theta_ddot_item_item_data
                theta_ddot_item.append(theta_ddot_item_item)

            theta_ddot.append(theta_ddot_item)

        zeta = []
        for zeta_item_data in self.zeta:
            zeta_item = zeta_item_data

            zeta.append(zeta_item)

        zeta_dot = []
        for zeta_dot_item_data in self.zeta_dot:
            zeta_dot_item = zeta_dot_item_data

            zeta_dot.append(zeta_dot_item)

        zeta_ddot = []
        for zeta_ddot_item_data in self.zeta_ddot:
            zeta_ddot_item = zeta_ddot_item_data

            zeta_ddot.append(zeta_ddot_item)

        beta = []
        for beta_item_data in self.beta:
            beta_item = []
            for beta_item_item_data in beta_item_data:
                beta_item_item: float | None
                beta_item_item = beta_item_item_data
                beta_item.append(beta_item_item)

            beta.append(beta_item)

        metrics = self.metrics.to_dict()

        summary = self.summary.to_dict()

        phi6: float | None
        phi6 = self.phi6

        cost: float | None
        cost = self.cost

        torque = []
        for torque_item_data in self.torque:
            torque_item = []
            for torque_item_item_data in torque_item_data:
                torque_item_item: float | None
                torque_item_item = torque_item_item_data
                torque_item.append(torque_item_item)

            torque.append(torque_item)

        current = []
        for current_item_data in self.current:
            current_item = []
            for current_item_item_data in current_item_data:
                current_item_item: float | None
                current_item_item = current_item_item_data
                current_item.append(current_item_item)

            current.append(current_item)

        current_rotor = []
        for current_rotor_item_data in self.current_rotor:
            current_rotor_item = []
            for current_rotor_item_item_data in current_rotor_item_data:
                current_rotor_item_item: float | None
                current_rotor_item_item = current_rotor_item_item_data
                current_rotor_item.append(current_rotor_item_item)

            current_rotor.append(current_rotor_item)

        solver = self.solver.to_dict()

        robot_name: None | str | Unset
        if isinstance(self.robot_name, Unset):
            robot_name = UNSET
        else:
            robot_name = self.robot_name

        task_name: None | str | Unset
        if isinstance(self.task_name, Unset):
            task_name = UNSET
        else:
            task_name = self.task_name

        current_friction: list[list[float | None]] | None | Unset
        if isinstance(self.current_friction, Unset):
            current_friction = UNSET
        elif isinstance(self.current_friction, list):
            current_friction = []
            for current_friction_type_0_item_data in self.current_friction:
                current_friction_type_0_item = []
                for current_friction_type_0_item_item_data in current_friction_type_0_item_data:
                    current_friction_type_0_item_item: float | None
                    current_friction_type_0_item_item = current_friction_type_0_item_item_data
                    current_friction_type_0_item.append(current_friction_type_0_item_item)

                current_friction.append(current_friction_type_0_item)

        else:
            current_friction = self.current_friction

        reference_zeta: list[list[float]] | None | Unset
        if isinstance(self.reference_zeta, Unset):
            reference_zeta = UNSET
        elif isinstance(self.reference_zeta, list):
            reference_zeta = []
            for reference_zeta_type_0_item_data in self.reference_zeta:
                reference_zeta_type_0_item = reference_zeta_type_0_item_data

                reference_zeta.append(reference_zeta_type_0_item)

        else:
            reference_zeta = self.reference_zeta

        field_dict: dict[str, Any] = {}
        field_dict.update(self.additional_properties)
        field_dict.update(
            {
                "strategy": strategy,
                "feasible": feasible,
                "violations": violations,
                "sample_period": sample_period,
                "t": t,
                "pose": pose,
                "pose_dot": pose_dot,
                "pose_ddot": pose_ddot,
                "theta": theta,
                "theta_dot": theta_dot,
                "theta_ddot": theta_ddot,
                "zeta": zeta,
                "zeta_dot": zeta_dot,
                "zeta_ddot": zeta_ddot,
                "beta": beta,
                "metrics": metrics,
                "summary": summary,
                "phi6": phi6,
                "cost": cost,
                "torque": torque,
                "current": current,
                "current_rotor": current_rotor,
                "solver": solver,
            }
        )
        if robot_name is not UNSET:
            field_dict["robot_name"] = robot_name
        if task_name is not UNSET:
            field_dict["task_name"] = task_name
        if current_friction is not UNSET:
            field_dict["current_friction"] = current_friction
        if reference_zeta is not UNSET:
            field_dict["reference_zeta"] = reference_zeta

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        from ..models.metric_summary import MetricSummary
        from ..models.metric_traces import MetricTraces
        from ..models.solver_report import SolverReport
        from ..models.violation import Violation

        d = dict(src_dict)
        strategy = d.pop("strategy")

        feasible = d.pop("feasible")

        violations = []
        _violations = d.pop("violations")
        for violations_item_data in _violations:
            violations_item = Violation.from_dict(violations_item_data)

            violations.append(violations_item)

        sample_period = d.pop("sample_period")

        t = cast(list[float], d.pop("t"))

        pose = []
        _pose = d.pop("pose")
        for pose_item_data in _pose:
            pose_item = cast(list[float], pose_item_data)

            pose.append(pose_item)

        pose_dot = []
        _pose_dot = d.pop("pose_dot")
        for pose_dot_item_data in _pose_dot:
            pose_dot_item = cast(list[float], pose_dot_item_data)

            pose_dot.append(pose_dot_item)

        pose_ddot = []
        _pose_ddot = d.pop("pose_ddot")
        for pose_ddot_item_data in _pose_ddot:
            pose_ddot_item = cast(list[float], pose_ddot_item_data)

            pose_ddot.append(pose_ddot_item)

        theta = []
        _theta = d.pop("theta")
        for theta_item_data in _theta:
            theta_item = []
            _theta_item = theta_item_data
            for theta_item_item_data in _theta_item:

                def _parse_theta_item_item(data: object) -> float | None:
                    if data is None:
                        return data
                    return cast(float | None, data)

                theta_item_item = _parse_theta_item_item(theta_item_item_data)

                theta_item.append(theta_item_item)

            theta.append(theta_item)

        theta_dot = []
        _theta_dot = d.pop("theta_dot")
        for theta_dot_item_data in _theta_dot:
            theta_dot_item = []
            _theta_dot_item = theta_dot_item_data
            for theta_dot_item_item_data in _theta_dot_item:

                def _parse_theta_dot_item_item(data: object) -> float | None:
                    if data is None:
                        return data
                    return cast(float | None, data)

                theta_dot_item_item = _parse_theta_dot_item_item(theta_dot_item_item_data)

                theta_dot_item.append(theta_dot_item_item)

            theta_dot.append(theta_dot_item)

        theta_ddot = []
        _theta_ddot = d.pop("theta_ddot")
        for theta_ddot_item_data in _theta_ddot:
            theta_ddot_item = []
            _theta_ddot_item = theta_ddot_item_data
            for theta_ddot_item_item_data in _theta_ddot_item:

                def _parse_theta_ddot_item_item(data: object) -> float | None:
                    if data is None:
                        return data
                    return cast(float | None, data)

                theta_ddot_item_item = _parse_theta_ddot_item_item(theta_ddot_item_item_data)

                theta_ddot_item.append(theta_ddot_item_item)

            theta_ddot.append(theta_ddot_item)

        zeta = []
        _zeta = d.pop("zeta")
        for zeta_item_data in _zeta:
            zeta_item = cast(list[float], zeta_item_data)

            zeta.append(zeta_item)

        zeta_dot = []
        _zeta_dot = d.pop("zeta_dot")
        for zeta_dot_item_data in _zeta_dot:
            zeta_dot_item = cast(list[float], zeta_dot_item_data)

            zeta_dot.append(zeta_dot_item)

        zeta_ddot = []
        _zeta_ddot = d.pop("zeta_ddot")
        for zeta_ddot_item_data in _zeta_ddot:
            zeta_ddot_item = cast(list[float], zeta_ddot_item_data)

            zeta_ddot.append(zeta_ddot_item)

        beta = []
        _beta = d.pop("beta")
        for beta_item_data in _beta:
            beta_item = []
            _beta_item = beta_item_data
            for beta_item_item_data in _beta_item:

                def _parse_beta_item_item(data: object) -> float | None:
                    if data is None:
                        return data
                    return cast(float | None, data)

                beta_item_item = _parse_beta_item_item(beta_item_item_data)

                beta_item.append(beta_item_item)

            beta.append(beta_item)

        metrics = MetricTraces.from_dict(d.pop("metrics"))

        summary = MetricSummary.from_dict(d.pop("summary"))

        def _parse_phi6(data: object) -> float | None:
            if data is None:
                return data
            return cast(float | None, data)

        phi6 = _parse_phi6(d.pop("phi6"))

        def _parse_cost(data: object) -> float | None:
            if data is None:
                return data
            return cast(float | None, data)

        cost = _parse_cost(d.pop("cost"))

        torque = []
        _torque = d.pop("torque")
        for torque_item_data in _torque:
            torque_item = []
            _torque_item = torque_item_data
            for torque_item_item_data in _torque_item:

                def _parse_torque_item_item(data: object) -> float | None:
                    if data is None:
                        return data
                    return cast(float | None, data)

                torque_item_item = _parse_torque_item_item(torque_item_item_data)

                torque_item.append(torque_item_item)

            torque.append(torque_item)

        current = []
        _current = d.pop("current")
        for current_item_data in _current:
            current_item = []
            _current_item = current_item_data
            for current_item_item_data in _current_item:

                def _parse_current_item_item(data: object) -> float | None:
                    if data is None:
                        return data
                    return cast(float | None, data)

                current_item_item = _parse_current_item_item(current_item_item_data)

                current_item.append(current_item_item)

            current.append(current_item)

        current_rotor = []
        _current_rotor = d.pop("current_rotor")
        for current_rotor_item_data in _current_rotor:
            current_rotor_item = []
            _current_rotor_item = current_rotor_item_data
            for current_rotor_item_item_data in _current_rotor_item:

                def _parse_current_rotor_item_item(data: object) -> float | None:
                    if data is None:
                        return data
                    return cast(float | None, data)

                current_rotor_item_item = _parse_current_rotor_item_item(current_rotor_item_item_data)

                current_rotor_item.append(current_rotor_item_item)

            current_rotor.append(current_rotor_item)

        solver = SolverReport.from_dict(d.pop("solver"))

        def _parse_robot_name(data: object) -> None | str | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(None | str | Unset, data)

        robot_name = _parse_robot_name(d.pop("robot_name", UNSET))

        def _parse_task_name(data: object) -> None | str | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(None | str | Unset, data)

        task_name = _parse_task_name(d.pop("task_name", UNSET))

        def _parse_current_friction(data: object) -> list[list[float | None]] | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            try:
                if not isinstance(data, list):
                    raise TypeError()
                current_friction_type_0 = []
                _current_friction_type_0 = data
                for current_friction_type_0_item_data in _current_friction_type_0:
                    current_friction_type_0_item = []
                    _current_friction_type_0_item = current_friction_type_0_item_data
                    for current_friction_type_0_item_item_data in _current_friction_type_0_item:

                        def _parse_current_friction_type_0_item_item(data: object) -> float | None:
                            if data is None:
                                return data
                            return cast(float | None, data)

                        current_friction_type_0_item_item = _parse_current_friction_type_0_item_item(
                            current_friction_type_0_item_item_data
                        )

                        current_friction_type_0_item.append(current_friction_type_0_item_item)

                    current_friction_type_0.append(current_friction_type_0_item)

                return current_friction_type_0
            except (TypeError, ValueError, AttributeError, KeyError):
                pass
            return cast(list[list[float | None]] | None | Unset, data)

        current_friction = _parse_current_friction(d.pop("current_friction", UNSET))

        def _parse_reference_zeta(data: object) -> list[list[float]] | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            try:
                if not isinstance(data, list):
                    raise TypeError()
                reference_zeta_type_0 = []
                _reference_zeta_type_0 = data
                for reference_zeta_type_0_item_data in _reference_zeta_type_0:
                    reference_zeta_type_0_item = cast(list[float], reference_zeta_type_0_item_data)

                    reference_zeta_type_0.append(reference_zeta_type_0_item)

                return reference_zeta_type_0
            except (TypeError, ValueError, AttributeError, KeyError):
                pass
            return cast(list[list[float]] | None | Unset, data)

        reference_zeta = _parse_reference_zeta(d.pop("reference_zeta", UNSET))

        plan = cls(
            strategy=strategy,
            feasible=feasible,
            violations=violations,
            sample_period=sample_period,
            t=t,
            pose=pose,
            pose_dot=pose_dot,
            pose_ddot=pose_ddot,
            theta=theta,
            theta_dot=theta_dot,
            theta_ddot=theta_ddot,
            zeta=zeta,
            zeta_dot=zeta_dot,
            zeta_ddot=zeta_ddot,
            beta=beta,
            metrics=metrics,
            summary=summary,
            phi6=phi6,
            cost=cost,
            torque=torque,
            current=current,
            current_rotor=current_rotor,
            solver=solver,
            robot_name=robot_name,
            task_name=task_name,
            current_friction=current_friction,
            reference_zeta=reference_zeta,
        )

        plan.additional_properties = d
        return plan

    @property
    def additional_keys(self) -> list[str]:
        return list(self.additional_properties.keys())

    def __getitem__(self, key: str) -> Any:
        return self.additional_properties[key]

    def __setitem__(self, key: str, value: Any) -> None:
        self.additional_properties[key] = value

    def __delitem__(self, key: str) -> None:
        del self.additional_properties[key]

    def __contains__(self, key: str) -> bool:
        return key in self.additional_properties
