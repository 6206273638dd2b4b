from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Self, TypeVar

from attrs import define as _attrs_define

T = TypeVar("T", bound="ApprovalRequest")


@_attrs_define
class ApprovalRequest:
    """`POST /v1/jobs/{id}/approval`.

    Example:
        {'rig': 'rig-1'}

    Attributes:
        rig (str): The rig the plan is approved for (1 to 64 characters: letters, digits, `-`, `_`, `.`).
    """

    rig: str

    def to_dict(self) -> dict[str, Any]:
        rig = self.rig

        field_dict: dict[str, Any] = {}

        field_dict.update(
            {
                "rig": rig,
            }
        )

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        d = dict(src_dict)
        rig = d.pop("rig")

        approval_request = cls(
            rig=rig,
        )

        return approval_request
