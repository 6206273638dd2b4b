from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Self, TypeVar, cast

from attrs import define as _attrs_define
from attrs import field as _attrs_field

from ..models.solver_status import SolverStatus

T = TypeVar("T", bound="Candidate")


@_attrs_define
class Candidate:
    """One strategy's plan as `auto` weighed it.

    Attributes:
        strategy (str): `non_redundant`, `direct_global`, `local` or `two_stage`.
        feasible (bool): Within every limit.
        cost (float | None): Its cost φ; null (−∞) where a sample is singular or unreachable.
        violation (float): Its violation measure V (model/docs/MODEL.md §9), 0 when feasible.
        status (SolverStatus): How a solver (or one stage of it) ended. Non-convergence is a result, not an error.
        chosen (bool): Whether it is the plan returned.
    """

    strategy: str
    feasible: bool
    cost: float | None
    violation: float
    status: SolverStatus
    chosen: bool
    additional_properties: dict[str, Any] = _attrs_field(init=False, factory=dict)

    def to_dict(self) -> dict[str, Any]:
        strategy = self.strategy

        feasible = self.feasible

        cost: float | None
        cost = self.cost

        violation = self.violation

        status = self.status.value

        chosen = self.chosen

        field_dict: dict[str, Any] = {}
        field_dict.update(self.additional_properties)
        field_dict.update(
            {
                "strategy": strategy,
                "feasible": feasible,
                "cost": cost,
                "violation": violation,
                "status": status,
                "chosen": chosen,
            }
        )

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        d = dict(src_dict)
        strategy = d.pop("strategy")

        feasible = d.pop("feasible")

        def _parse_cost(data: object) -> float | None:
            if data is None:
                return data
            return cast(float | None, data)

        cost = _parse_cost(d.pop("cost"))

        violation = d.pop("violation")

        status = SolverStatus(d.pop("status"))

        chosen = d.pop("chosen")

        candidate = cls(
            strategy=strategy,
            feasible=feasible,
            cost=cost,
            violation=violation,
            status=status,
            chosen=chosen,
        )

        candidate.additional_properties = d
        return candidate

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
