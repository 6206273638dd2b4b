from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Self, TypeVar
from uuid import UUID

from attrs import define as _attrs_define

T = TypeVar("T", bound="StartRequest")


@_attrs_define
class StartRequest:
    """`POST /v1/jobs/{id}/start` `{rig, plan_sha256, execution_id}`: the agent tells the service,
    before its first motion frame, that it starts executing the job it leased. The approval is
    spent: the job is never leased again. The execution's record (from the agent, or from the
    service when the started lease expires without one) carries the same `execution_id`.

        Example:
            {'execution_id': '01937a4e-8f1c-7cc2-9b5e-2f0f6f1e0a12', 'plan_sha256':
                '9f2c0e1d6b0c4f4e8a0d2b7d1c9e3f5a6b7c8d9e0f1a2b3c4d5e6f708192a3b4', 'rig': 'rig-1'}

        Attributes:
            rig (str): The rig (must match the approval).
            plan_sha256 (str): Digest of the plan about to run (must match the approval).
            execution_id (UUID): The agent's id for this execution (a UUID it spooled with its "started" mark); its
                record must name the same id.
    """

    rig: str
    plan_sha256: str
    execution_id: UUID

    def to_dict(self) -> dict[str, Any]:
        rig = self.rig

        plan_sha256 = self.plan_sha256

        execution_id = str(self.execution_id)

        field_dict: dict[str, Any] = {}

        field_dict.update(
            {
                "rig": rig,
                "plan_sha256": plan_sha256,
                "execution_id": execution_id,
            }
        )

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        d = dict(src_dict)
        rig = d.pop("rig")

        plan_sha256 = d.pop("plan_sha256")

        execution_id = UUID(d.pop("execution_id"))

        start_request = cls(
            rig=rig,
            plan_sha256=plan_sha256,
            execution_id=execution_id,
        )

        return start_request
