from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Self, TypeVar

from attrs import define as _attrs_define

T = TypeVar("T", bound="LeaseRequest")


@_attrs_define
class LeaseRequest:
    """`POST /v1/agent/lease`.

    Example:
        {'rig': 'rig-1'}

    Attributes:
        rig (str): The rig this agent drives.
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

        lease_request = cls(
            rig=rig,
        )

        return lease_request
