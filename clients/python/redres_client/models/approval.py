from __future__ import annotations

import datetime
from collections.abc import Mapping
from typing import Any, Self, TypeVar

from attrs import define as _attrs_define
from attrs import field as _attrs_field

T = TypeVar("T", bound="Approval")


@_attrs_define
class Approval:
    """Who approved a plan, when, for which rig, and the digest of exactly what was approved.

    Example:
        {'approved_at': '2026-12-15T01:02:03Z', 'approved_by': 'alice', 'plan_sha256':
            '9f2c0e1d6b0c4f4e8a0d2b7d1c9e3f5a6b7c8d9e0f1a2b3c4d5e6f708192a3b4', 'rig': 'rig-1'}

    Attributes:
        plan_sha256 (str): SHA-256 (hex) of the plan's canonical JSON (compact, object keys sorted).
        approved_by (str): Name of the approver's token.
        approved_at (datetime.datetime): When (RFC 3339, UTC).
        rig (str): The rig the plan may run on.
    """

    plan_sha256: str
    approved_by: str
    approved_at: datetime.datetime
    rig: str
    additional_properties: dict[str, Any] = _attrs_field(init=False, factory=dict)

    def to_dict(self) -> dict[str, Any]:
        plan_sha256 = self.plan_sha256

        approved_by = self.approved_by

        approved_at = self.approved_at.isoformat()

        rig = self.rig

        field_dict: dict[str, Any] = {}
        field_dict.update(self.additional_properties)
        field_dict.update(
            {
                "plan_sha256": plan_sha256,
                "approved_by": approved_by,
                "approved_at": approved_at,
                "rig": rig,
            }
        )

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        d = dict(src_dict)
        plan_sha256 = d.pop("plan_sha256")

        approved_by = d.pop("approved_by")

        approved_at = datetime.datetime.fromisoformat(d.pop("approved_at"))

        rig = d.pop("rig")

        approval = cls(
            plan_sha256=plan_sha256,
            approved_by=approved_by,
            approved_at=approved_at,
            rig=rig,
        )

        approval.additional_properties = d
        return approval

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
