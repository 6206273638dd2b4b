from __future__ import annotations

import datetime
from collections.abc import Mapping
from typing import Any, Self, TypeVar
from uuid import UUID

from attrs import define as _attrs_define
from attrs import field as _attrs_field

T = TypeVar("T", bound="ExecutionStart")


@_attrs_define
class ExecutionStart:
    """A started execution of a job (`200` answer of `POST /v1/jobs/{id}/start`, and
    `Job.execution`).

        Attributes:
            execution_id (UUID): The execution's id (the id of its record).
            started_by (str): Name of the agent token that started it.
            started_at (datetime.datetime): When the service took the start (RFC 3339, UTC).
            lease_expires_at (datetime.datetime): Until when the started execution is the agent's: without a final record by
                then the
                service records it `failed` ("agent lost during execution").
            recorded (bool): Whether a final record exists.
    """

    execution_id: UUID
    started_by: str
    started_at: datetime.datetime
    lease_expires_at: datetime.datetime
    recorded: bool
    additional_properties: dict[str, Any] = _attrs_field(init=False, factory=dict)

    def to_dict(self) -> dict[str, Any]:
        execution_id = str(self.execution_id)

        started_by = self.started_by

        started_at = self.started_at.isoformat()

        lease_expires_at = self.lease_expires_at.isoformat()

        recorded = self.recorded

        field_dict: dict[str, Any] = {}
        field_dict.update(self.additional_properties)
        field_dict.update(
            {
                "execution_id": execution_id,
                "started_by": started_by,
                "started_at": started_at,
                "lease_expires_at": lease_expires_at,
                "recorded": recorded,
            }
        )

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        d = dict(src_dict)
        execution_id = UUID(d.pop("execution_id"))

        started_by = d.pop("started_by")

        started_at = datetime.datetime.fromisoformat(d.pop("started_at"))

        lease_expires_at = datetime.datetime.fromisoformat(d.pop("lease_expires_at"))

        recorded = d.pop("recorded")

        execution_start = cls(
            execution_id=execution_id,
            started_by=started_by,
            started_at=started_at,
            lease_expires_at=lease_expires_at,
            recorded=recorded,
        )

        execution_start.additional_properties = d
        return execution_start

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
