from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, Self, TypeVar, cast
from uuid import UUID

from attrs import define as _attrs_define

from ..models.execution_status import ExecutionStatus
from ..types import UNSET, Unset

if TYPE_CHECKING:
    from ..models.drive_samples import DriveSamples
    from ..models.execution_event import ExecutionEvent


T = TypeVar("T", bound="ExecutionReport")


@_attrs_define
class ExecutionReport:
    """`POST /v1/jobs/{id}/executions`: what happened on the rig.

    Example:
        {'events': [{'kind': 'started', 't': 0.0}, {'kind': 'finished', 't': 1.3}], 'plan_sha256':
            '9f2c0e1d6b0c4f4e8a0d2b7d1c9e3f5a6b7c8d9e0f1a2b3c4d5e6f708192a3b4', 'rig': 'rig-1', 'samples': [{'current':
            [0.1, 0.12], 'input': 4, 't': [0.0, 0.005]}], 'status': 'completed'}

    Attributes:
        rig (str): The rig it ran on (must match the approval).
        plan_sha256 (str): Digest of the plan that was executed (must match the approval).
        status (ExecutionStatus): How an execution on the rig ended (or how far it got).
        events (list[ExecutionEvent] | Unset): Events in time order.
        samples (list[DriveSamples] | Unset): Measured samples per drive.
        execution_id (None | Unset | UUID): The execution this record closes (the id given to `POST
            /v1/jobs/{id}/start`); it
            becomes the record's `id`. One record per execution id: a record posted again with the
            same id is answered with the stored one, and an agent's record replaces the one the
            service wrote when it presumed the agent lost. Absent for a refusal before any start.
    """

    rig: str
    plan_sha256: str
    status: ExecutionStatus
    events: list[ExecutionEvent] | Unset = UNSET
    samples: list[DriveSamples] | Unset = UNSET
    execution_id: None | Unset | UUID = UNSET

    def to_dict(self) -> dict[str, Any]:
        rig = self.rig

        plan_sha256 = self.plan_sha256

        status = self.status.value

        events: list[dict[str, Any]] | Unset = UNSET
        if not isinstance(self.events, Unset):
            events = []
            for events_item_data in self.events:
                events_item = events_item_data.to_dict()
                events.append(events_item)

        samples: list[dict[str, Any]] | Unset = UNSET
        if not isinstance(self.samples, Unset):
            samples = []
            for samples_item_data in self.samples:
                samples_item = samples_item_data.to_dict()
                samples.append(samples_item)

        execution_id: None | str | Unset
        if isinstance(self.execution_id, Unset):
            execution_id = UNSET
        elif isinstance(self.execution_id, UUID):
            execution_id = str(self.execution_id)
        else:
            execution_id = self.execution_id

        field_dict: dict[str, Any] = {}

        field_dict.update(
            {
                "rig": rig,
                "plan_sha256": plan_sha256,
                "status": status,
            }
        )
        if events is not UNSET:
            field_dict["events"] = events
        if samples is not UNSET:
            field_dict["samples"] = samples
        if execution_id is not UNSET:
            field_dict["execution_id"] = execution_id

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        from ..models.drive_samples import DriveSamples
        from ..models.execution_event import ExecutionEvent

        d = dict(src_dict)
        rig = d.pop("rig")

        plan_sha256 = d.pop("plan_sha256")

        status = ExecutionStatus(d.pop("status"))

        _events = d.pop("events", UNSET)
        events: list[ExecutionEvent] | Unset = UNSET
        if _events is not UNSET:
            events = []
            for events_item_data in _events:
                events_item = ExecutionEvent.from_dict(events_item_data)

                events.append(events_item)

        _samples = d.pop("samples", UNSET)
        samples: list[DriveSamples] | Unset = UNSET
        if _samples is not UNSET:
            samples = []
            for samples_item_data in _samples:
                samples_item = DriveSamples.from_dict(samples_item_data)

                samples.append(samples_item)

        def _parse_execution_id(data: object) -> None | Unset | UUID:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            try:
                if not isinstance(data, str):
                    raise TypeError()
                execution_id_type_0 = UUID(data)

                return execution_id_type_0
            except (TypeError, ValueError, AttributeError, KeyError):
                pass
            return cast(None | Unset | UUID, data)

        execution_id = _parse_execution_id(d.pop("execution_id", UNSET))

        execution_report = cls(
            rig=rig,
            plan_sha256=plan_sha256,
            status=status,
            events=events,
            samples=samples,
            execution_id=execution_id,
        )

        return execution_report
