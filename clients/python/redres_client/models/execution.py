from __future__ import annotations

import datetime
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, Self, TypeVar
from uuid import UUID

from attrs import define as _attrs_define
from attrs import field as _attrs_field

from ..models.execution_status import ExecutionStatus
from ..types import UNSET, Unset

if TYPE_CHECKING:
    from ..models.drive_samples import DriveSamples
    from ..models.execution_event import ExecutionEvent


T = TypeVar("T", bound="Execution")


@_attrs_define
class Execution:
    """A stored execution record (`201` answer, and items of `GET /v1/jobs/{id}/executions`).

    Attributes:
        rig (str): The rig it ran on (must match the approval).
        plan_sha256 (str): Digest of the plan that was executed (must match the approval).
        status (ExecutionStatus): How an execution on the rig ended (or how far it got).
        id (UUID): Record id.
        job_id (UUID): The job executed.
        recorded_by (str): Name of the agent token that posted it.
        recorded_at (datetime.datetime): When it was stored.
        events (list[ExecutionEvent] | Unset): Events in time order.
        samples (list[DriveSamples] | Unset): Measured samples per drive.
    """

    rig: str
    plan_sha256: str
    status: ExecutionStatus
    id: UUID
    job_id: UUID
    recorded_by: str
    recorded_at: datetime.datetime
    events: list[ExecutionEvent] | Unset = UNSET
    samples: list[DriveSamples] | Unset = UNSET
    additional_properties: dict[str, Any] = _attrs_field(init=False, factory=dict)

    def to_dict(self) -> dict[str, Any]:
        rig = self.rig

        plan_sha256 = self.plan_sha256

        status = self.status.value

        id = str(self.id)

        job_id = str(self.job_id)

        recorded_by = self.recorded_by

        recorded_at = self.recorded_at.isoformat()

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

        field_dict: dict[str, Any] = {}
        field_dict.update(self.additional_properties)
        field_dict.update(
            {
                "rig": rig,
                "plan_sha256": plan_sha256,
                "status": status,
                "id": id,
                "job_id": job_id,
                "recorded_by": recorded_by,
                "recorded_at": recorded_at,
            }
        )
        if events is not UNSET:
            field_dict["events"] = events
        if samples is not UNSET:
            field_dict["samples"] = samples

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        from ..models.drive_samples import DriveSamples
        from ..models.execution_event import ExecutionEvent

        d = dict(src_dict)
        rig = d.pop("rig")

        plan_sha256 = d.pop("plan_sha256")

        status = ExecutionStatus(d.pop("status"))

        id = UUID(d.pop("id"))

        job_id = UUID(d.pop("job_id"))

        recorded_by = d.pop("recorded_by")

        recorded_at = datetime.datetime.fromisoformat(d.pop("recorded_at"))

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

        execution = cls(
            rig=rig,
            plan_sha256=plan_sha256,
            status=status,
            id=id,
            job_id=job_id,
            recorded_by=recorded_by,
            recorded_at=recorded_at,
            events=events,
            samples=samples,
        )

        execution.additional_properties = d
        return execution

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
