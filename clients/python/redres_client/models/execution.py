from __future__ import annotations

import datetime
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, Self, TypeVar, cast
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
    """The OpenAPI schema of [`Execution`] (named `Execution`), written out flat. utoipa renders the
    `#[serde(flatten)]` report as an `allOf` with [`ExecutionReport`], whose
    `additionalProperties: false` (it denies unknown fields) then rejects the record's own `id`,
    `job_id`, `recorded_by`, `recorded_at`: every real record violated the spec (schemathesis).
    A test checks that the fields here are exactly the serialized record's.

        Attributes:
            id (UUID): Record id.
            job_id (UUID): The job executed.
            recorded_by (str): Name of the agent token that posted it.
            recorded_at (datetime.datetime): When it was stored (RFC 3339, UTC).
            rig (str): The rig it ran on.
            plan_sha256 (str): Digest of the plan that was executed.
            status (ExecutionStatus): How an execution on the rig ended (or how far it got).
            events (list[ExecutionEvent]): Events in time order.
            samples (list[DriveSamples]): Measured samples per drive.
            execution_id (None | Unset | UUID): The execution this record closes (equal to `id`), when it was started.
    """

    id: UUID
    job_id: UUID
    recorded_by: str
    recorded_at: datetime.datetime
    rig: str
    plan_sha256: str
    status: ExecutionStatus
    events: list[ExecutionEvent]
    samples: list[DriveSamples]
    execution_id: None | Unset | UUID = UNSET
    additional_properties: dict[str, Any] = _attrs_field(init=False, factory=dict)

    def to_dict(self) -> dict[str, Any]:
        id = str(self.id)

        job_id = str(self.job_id)

        recorded_by = self.recorded_by

        recorded_at = self.recorded_at.isoformat()

        rig = self.rig

        plan_sha256 = self.plan_sha256

        status = self.status.value

        events = []
        for events_item_data in self.events:
            events_item = events_item_data.to_dict()
            events.append(events_item)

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
        field_dict.update(self.additional_properties)
        field_dict.update(
            {
                "id": id,
                "job_id": job_id,
                "recorded_by": recorded_by,
                "recorded_at": recorded_at,
                "rig": rig,
                "plan_sha256": plan_sha256,
                "status": status,
                "events": events,
                "samples": samples,
            }
        )
        if execution_id is not UNSET:
            field_dict["execution_id"] = execution_id

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        from ..models.drive_samples import DriveSamples
        from ..models.execution_event import ExecutionEvent

        d = dict(src_dict)
        id = UUID(d.pop("id"))

        job_id = UUID(d.pop("job_id"))

        recorded_by = d.pop("recorded_by")

        recorded_at = datetime.datetime.fromisoformat(d.pop("recorded_at"))

        rig = d.pop("rig")

        plan_sha256 = d.pop("plan_sha256")

        status = ExecutionStatus(d.pop("status"))

        events = []
        _events = d.pop("events")
        for events_item_data in _events:
            events_item = ExecutionEvent.from_dict(events_item_data)

            events.append(events_item)

        samples = []
        _samples = d.pop("samples")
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

        execution = cls(
            id=id,
            job_id=job_id,
            recorded_by=recorded_by,
            recorded_at=recorded_at,
            rig=rig,
            plan_sha256=plan_sha256,
            status=status,
            events=events,
            samples=samples,
            execution_id=execution_id,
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
