from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, Self, TypeVar, cast

from attrs import define as _attrs_define
from attrs import field as _attrs_field

if TYPE_CHECKING:
    from ..models.estimate import Estimate
    from ..models.identifiability import Identifiability
    from ..models.record_fit import RecordFit
    from ..models.robot_spec import RobotSpec


T = TypeVar("T", bound="Identification")


@_attrs_define
class Identification:
    """The result of [`identify`].

    Attributes:
        robot (RobotSpec): A planar 3PRRR, as written in `robot.default.json` (model/docs/MODEL.md §1). Example:
            {'chains': [{'carriage': {'mass': 1.5}, 'elbow': 1, 'guide_angle': 0.0, 'guide_center': [1.8369701987210297e-17,
            -0.3], 'l2': 0.25, 'l3': 0.25, 'link1': {'com': 0.125, 'inertia_cm': 0.0016, 'mass': 0.3}, 'link2': {'com':
            0.125, 'inertia_cm': 0.0013, 'mass': 0.25}, 'platform_anchor': [6.123233995736766e-18, -0.1],
            'prismatic_actuator': {'current_continuous': 5.0, 'current_peak': 10.0, 'efficiency': 0.91, 'gear_ratio': 3.5,
            'rotor_inertia': 0.0001, 'screw_lead': 0.01, 'torque_constant': 0.0534}, 'revolute_actuator':
            {'current_continuous': 5.0, 'current_peak': 10.0, 'efficiency': 0.91, 'gear_ratio': 3.5, 'rotor_inertia':
            0.0001, 'torque_constant': 0.0534}, 'zeta_lock': 0.0, 'zeta_max': 0.25, 'zeta_min': -0.25}, {'carriage':
            {'mass': 1.5}, 'elbow': 1, 'guide_angle': 2.0943951023931953, 'guide_center': [0.2598076211353316,
            0.14999999999999997], 'l2': 0.25, 'l3': 0.25, 'link1': {'com': 0.125, 'inertia_cm': 0.0016, 'mass': 0.3},
            'link2': {'com': 0.125, 'inertia_cm': 0.0013, 'mass': 0.25}, 'platform_anchor': [0.08660254037844388,
            0.049999999999999996], 'prismatic_actuator': {'current_continuous': 5.0, 'current_peak': 10.0, 'efficiency':
            0.91, 'gear_ratio': 3.5, 'rotor_inertia': 0.0001, 'screw_lead': 0.01, 'torque_constant': 0.0534},
            'revolute_actuator': {'current_continuous': 5.0, 'current_peak': 10.0, 'efficiency': 0.91, 'gear_ratio': 3.5,
            'rotor_inertia': 0.0001, 'torque_constant': 0.0534}, 'zeta_lock': 0.0, 'zeta_max': 0.25, 'zeta_min': -0.25},
            {'carriage': {'mass': 1.5}, 'elbow': 1, 'guide_angle': -2.0943951023931953, 'guide_center':
            [-0.2598076211353316, 0.14999999999999997], 'l2': 0.25, 'l3': 0.25, 'link1': {'com': 0.125, 'inertia_cm':
            0.0016, 'mass': 0.3}, 'link2': {'com': 0.125, 'inertia_cm': 0.0013, 'mass': 0.25}, 'platform_anchor':
            [-0.08660254037844388, 0.049999999999999996], 'prismatic_actuator': {'current_continuous': 5.0, 'current_peak':
            10.0, 'efficiency': 0.91, 'gear_ratio': 3.5, 'rotor_inertia': 0.0001, 'screw_lead': 0.01, 'torque_constant':
            0.0534}, 'revolute_actuator': {'current_continuous': 5.0, 'current_peak': 10.0, 'efficiency': 0.91,
            'gear_ratio': 3.5, 'rotor_inertia': 0.0001, 'torque_constant': 0.0534}, 'zeta_lock': 0.0, 'zeta_max': 0.25,
            'zeta_min': -0.25}], 'characteristic_length': 0.14142135623730953, 'name': '3PRRR prototype (EESC-USP), assumed
            parameters', 'platform': {'inertia': 0.00125, 'mass': 0.5}}.
        estimates (list[Estimate]): Every fitted parameter: friction per actuator, then the inertial base parameters.
        condition_number (float): Condition number of the weighted regressor with its columns scaled to unit norm.
        rows (int): Rows of the fit (samples × inputs over the fitted records).
        identifiability (list[Identifiability]): Per standard inertial parameter, whether it is identifiable (with
            `inertial`).
        records (list[RecordFit]): Per record, the current residual before and after.
        notes (list[str]): What the fit had to decide (estimates clamped to 0, inertial values not applied).
    """

    robot: RobotSpec
    estimates: list[Estimate]
    condition_number: float
    rows: int
    identifiability: list[Identifiability]
    records: list[RecordFit]
    notes: list[str]
    additional_properties: dict[str, Any] = _attrs_field(init=False, factory=dict)

    def to_dict(self) -> dict[str, Any]:
        robot = self.robot.to_dict()

        estimates = []
        for estimates_item_data in self.estimates:
            estimates_item = estimates_item_data.to_dict()
            estimates.append(estimates_item)

        condition_number = self.condition_number

        rows = self.rows

        identifiability = []
        for identifiability_item_data in self.identifiability:
            identifiability_item = identifiability_item_data.to_dict()
            identifiability.append(identifiability_item)

        records = []
        for records_item_data in self.records:
            records_item = records_item_data.to_dict()
            records.append(records_item)

        notes = self.notes

        field_dict: dict[str, Any] = {}
        field_dict.update(self.additional_properties)
        field_dict.update(
            {
                "robot": robot,
                "estimates": estimates,
                "condition_number": condition_number,
                "rows": rows,
                "identifiability": identifiability,
                "records": records,
                "notes": notes,
            }
        )

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        from ..models.estimate import Estimate
        from ..models.identifiability import Identifiability
        from ..models.record_fit import RecordFit
        from ..models.robot_spec import RobotSpec

        d = dict(src_dict)
        robot = RobotSpec.from_dict(d.pop("robot"))

        estimates = []
        _estimates = d.pop("estimates")
        for estimates_item_data in _estimates:
            estimates_item = Estimate.from_dict(estimates_item_data)

            estimates.append(estimates_item)

        condition_number = d.pop("condition_number")

        rows = d.pop("rows")

        identifiability = []
        _identifiability = d.pop("identifiability")
        for identifiability_item_data in _identifiability:
            identifiability_item = Identifiability.from_dict(identifiability_item_data)

            identifiability.append(identifiability_item)

        records = []
        _records = d.pop("records")
        for records_item_data in _records:
            records_item = RecordFit.from_dict(records_item_data)

            records.append(records_item)

        notes = cast(list[str], d.pop("notes"))

        identification = cls(
            robot=robot,
            estimates=estimates,
            condition_number=condition_number,
            rows=rows,
            identifiability=identifiability,
            records=records,
            notes=notes,
        )

        identification.additional_properties = d
        return identification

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
