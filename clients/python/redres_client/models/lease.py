from __future__ import annotations

import datetime
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, Self, TypeVar
from uuid import UUID

from attrs import define as _attrs_define
from attrs import field as _attrs_field

if TYPE_CHECKING:
    from ..models.approval import Approval


T = TypeVar("T", bound="Lease")


@_attrs_define
class Lease:
    """`200` answer of `POST /v1/agent/lease`: an approved job to execute, leased to the caller.

    Attributes:
        job_id (UUID): The job to execute; fetch its plan at `plan_url`.
        plan_sha256 (str): Digest the agent must check the fetched plan against.
        approval (Approval): Who approved a plan, when, for which rig, and the digest of exactly what was approved.
            Example: {'approved_at': '2026-12-15T01:02:03Z', 'approved_by': 'alice', 'plan_sha256':
            '9f2c0e1d6b0c4f4e8a0d2b7d1c9e3f5a6b7c8d9e0f1a2b3c4d5e6f708192a3b4', 'rig': 'rig-1'}.
        lease_expires_at (datetime.datetime): Until when the job is reserved for this agent; post an execution record
            before then
            (or lease again to renew), or the job is offered to another agent.
        plan_url (str): Where to fetch the plan (`/v1/jobs/{id}/plan`).
    """

    job_id: UUID
    plan_sha256: str
    approval: Approval
    lease_expires_at: datetime.datetime
    plan_url: str
    additional_properties: dict[str, Any] = _attrs_field(init=False, factory=dict)

    def to_dict(self) -> dict[str, Any]:
        job_id = str(self.job_id)

        plan_sha256 = self.plan_sha256

        approval = self.approval.to_dict()

        lease_expires_at = self.lease_expires_at.isoformat()

        plan_url = self.plan_url

        field_dict: dict[str, Any] = {}
        field_dict.update(self.additional_properties)
        field_dict.update(
            {
                "job_id": job_id,
                "plan_sha256": plan_sha256,
                "approval": approval,
                "lease_expires_at": lease_expires_at,
                "plan_url": plan_url,
            }
        )

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        from ..models.approval import Approval

        d = dict(src_dict)
        job_id = UUID(d.pop("job_id"))

        plan_sha256 = d.pop("plan_sha256")

        approval = Approval.from_dict(d.pop("approval"))

        lease_expires_at = datetime.datetime.fromisoformat(d.pop("lease_expires_at"))

        plan_url = d.pop("plan_url")

        lease = cls(
            job_id=job_id,
            plan_sha256=plan_sha256,
            approval=approval,
            lease_expires_at=lease_expires_at,
            plan_url=plan_url,
        )

        lease.additional_properties = d
        return lease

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
