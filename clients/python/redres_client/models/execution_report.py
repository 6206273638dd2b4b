from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, Self, TypeVar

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
    """

    rig: str
    plan_sha256: str
    status: ExecutionStatus
    events: list[ExecutionEvent] | Unset = UNSET
    samples: list[DriveSamples] | Unset = UNSET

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

        execution_report = cls(
            rig=rig,
            plan_sha256=plan_sha256,
            status=status,
            events=events,
            samples=samples,
        )

        return execution_report
