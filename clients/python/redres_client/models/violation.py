from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Self, TypeVar, cast

from attrs import define as _attrs_define
from attrs import field as _attrs_field

from ..models.violation_kind import ViolationKind
from ..types import UNSET, Unset

T = TypeVar("T", bound="Violation")


@_attrs_define
class Violation:
    """One reason a plan is infeasible.

    Attributes:
        kind (ViolationKind): Kind of a feasibility violation.
        value (float | None): The offending value (units of the kind).
        limit (float | None): The limit it violates (units of the kind).
        message (str): Human-readable sentence: what, where, by how much.
        sample (int | None | Unset): Sample index (0-based) where it happens; absent for whole-task limits (continuous
            current).
        t (float | None | Unset): Time of that sample (s).
        chain (int | None | Unset): Chain number, 1..=3, for kinematic violations.
        input_ (int | None | Unset): Input number, 1..=n (θ₁, θ₂, θ₃, ζ₁, ζ₂, ζ₃), for actuator violations.
        excess (float | None | Unset): The margin by which it is violated, ≥ 0, in the units of the kind: |value −
            limit|
            for currents (A), travel (m), reach (m), conditioning (κ(A′) − `max_condition`) and the
            serial threshold; absent where a sign change is the violation (a singularity crossed
            between samples, or met exactly).
    """

    kind: ViolationKind
    value: float | None
    limit: float | None
    message: str
    sample: int | None | Unset = UNSET
    t: float | None | Unset = UNSET
    chain: int | None | Unset = UNSET
    input_: int | None | Unset = UNSET
    excess: float | None | Unset = UNSET
    additional_properties: dict[str, Any] = _attrs_field(init=False, factory=dict)

    def to_dict(self) -> dict[str, Any]:
        kind = self.kind.value

        value: float | None
        value = self.value

        limit: float | None
        limit = self.limit

        message = self.message

        sample: int | None | Unset
        if isinstance(self.sample, Unset):
            sample = UNSET
        else:
            sample = self.sample

        t: float | None | Unset
        if isinstance(self.t, Unset):
            t = UNSET
        else:
            t = self.t

        chain: int | None | Unset
        if isinstance(self.chain, Unset):
            chain = UNSET
        else:
            chain = self.chain

        input_: int | None | Unset
        if isinstance(self.input_, Unset):
            input_ = UNSET
        else:
            input_ = self.input_

        excess: float | None | Unset
        if isinstance(self.excess, Unset):
            excess = UNSET
        else:
            excess = self.excess

        field_dict: dict[str, Any] = {}
        field_dict.update(self.additional_properties)
        field_dict.update(
            {
                "kind": kind,
                "value": value,
                "limit": limit,
                "message": message,
            }
        )
        if sample is not UNSET:
            field_dict["sample"] = sample
        if t is not UNSET:
            field_dict["t"] = t
        if chain is not UNSET:
            field_dict["chain"] = chain
        if input_ is not UNSET:
            field_dict["input"] = input_
        if excess is not UNSET:
            field_dict["excess"] = excess

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        d = dict(src_dict)
        kind = ViolationKind(d.pop("kind"))

        def _parse_value(data: object) -> float | None:
            if data is None:
                return data
            return cast(float | None, data)

        value = _parse_value(d.pop("value"))

        def _parse_limit(data: object) -> float | None:
            if data is None:
                return data
            return cast(float | None, data)

        limit = _parse_limit(d.pop("limit"))

        message = d.pop("message")

        def _parse_sample(data: object) -> int | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(int | None | Unset, data)

        sample = _parse_sample(d.pop("sample", UNSET))

        def _parse_t(data: object) -> float | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(float | None | Unset, data)

        t = _parse_t(d.pop("t", UNSET))

        def _parse_chain(data: object) -> int | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(int | None | Unset, data)

        chain = _parse_chain(d.pop("chain", UNSET))

        def _parse_input_(data: object) -> int | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(int | None | Unset, data)

        input_ = _parse_input_(d.pop("input", UNSET))

        def _parse_excess(data: object) -> float | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(float | None | Unset, data)

        excess = _parse_excess(d.pop("excess", UNSET))

        violation = cls(
            kind=kind,
            value=value,
            limit=limit,
            message=message,
            sample=sample,
            t=t,
            chain=chain,
            input_=input_,
            excess=excess,
        )

        violation.additional_properties = d
        return violation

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
