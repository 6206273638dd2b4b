from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, Self, TypeVar, cast

from attrs import define as _attrs_define

from ..types import UNSET, Unset

if TYPE_CHECKING:
    from ..models.identify_record import IdentifyRecord
    from ..models.robot_spec import RobotSpec


T = TypeVar("T", bound="IdentifyRequest")


@_attrs_define
class IdentifyRequest:
    """`POST /v1/identify`: fit a robot's friction (and inertial base parameters) to execution
    records (model/docs/MODEL.md §11).

        Example:
            {'inertial': True, 'records': [{'id': '01937a4e-8f1c-7cc2-9b5e-2f0f6f1e0a12', 'samples': [{'current': [0.11,
                0.12], 'input': 1, 'position': [0.52, 0.521], 't': [0.0, 0.005]}]}]}

        Attributes:
            records (list[IdentifyRecord]): The records to fit: stored execution records as `GET /v1/jobs/{id}/executions`
                returns them (their `samples` with `t`, `position` and `current` of all six inputs).
            robot (None | RobotSpec | Unset):
            check (list[IdentifyRecord] | Unset): Records the fit does not see, to check its prediction on.
            inertial (bool | Unset): Also fit the identifiable inertial base parameters.
            window (float | None | Unset): Width of the window that differentiates the positions (s), > 0; default 0.4.
    """

    records: list[IdentifyRecord]
    robot: None | RobotSpec | Unset = UNSET
    check: list[IdentifyRecord] | Unset = UNSET
    inertial: bool | Unset = UNSET
    window: float | None | Unset = UNSET

    def to_dict(self) -> dict[str, Any]:
        from ..models.robot_spec import RobotSpec

        records = []
        for records_item_data in self.records:
            records_item = records_item_data.to_dict()
            records.append(records_item)

        robot: dict[str, Any] | None | Unset
        if isinstance(self.robot, Unset):
            robot = UNSET
        elif isinstance(self.robot, RobotSpec):
            robot = self.robot.to_dict()
        else:
            robot = self.robot

        check: list[dict[str, Any]] | Unset = UNSET
        if not isinstance(self.check, Unset):
            check = []
            for check_item_data in self.check:
                check_item = check_item_data.to_dict()
                check.append(check_item)

        inertial = self.inertial

        window: float | None | Unset
        if isinstance(self.window, Unset):
            window = UNSET
        else:
            window = self.window

        field_dict: dict[str, Any] = {}

        field_dict.update(
            {
                "records": records,
            }
        )
        if robot is not UNSET:
            field_dict["robot"] = robot
        if check is not UNSET:
            field_dict["check"] = check
        if inertial is not UNSET:
            field_dict["inertial"] = inertial
        if window is not UNSET:
            field_dict["window"] = window

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        from ..models.identify_record import IdentifyRecord
        from ..models.robot_spec import RobotSpec

        d = dict(src_dict)
        records = []
        _records = d.pop("records")
        for records_item_data in _records:
            records_item = IdentifyRecord.from_dict(records_item_data)

            records.append(records_item)

        def _parse_robot(data: object) -> None | RobotSpec | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            try:
                if not isinstance(data, dict):
                    raise TypeError()
                robot_type_1 = RobotSpec.from_dict(data)

                return robot_type_1
            except (TypeError, ValueError, AttributeError, KeyError):
                pass
            return cast(None | RobotSpec | Unset, data)

        robot = _parse_robot(d.pop("robot", UNSET))

        _check = d.pop("check", UNSET)
        check: list[IdentifyRecord] | Unset = UNSET
        if _check is not UNSET:
            check = []
            for check_item_data in _check:
                check_item = IdentifyRecord.from_dict(check_item_data)

                check.append(check_item)

        inertial = d.pop("inertial", UNSET)

        def _parse_window(data: object) -> float | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(float | None | Unset, data)

        window = _parse_window(d.pop("window", UNSET))

        identify_request = cls(
            records=records,
            robot=robot,
            check=check,
            inertial=inertial,
            window=window,
        )

        return identify_request
