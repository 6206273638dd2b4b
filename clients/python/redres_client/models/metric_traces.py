from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Self, TypeVar, cast

from attrs import define as _attrs_define
from attrs import field as _attrs_field

T = TypeVar("T", bound="MetricTraces")


@_attrs_define
class MetricTraces:
    """Per-sample metric traces (MODEL.md §5), one value per sample; `null` where undefined.

    Attributes:
        phi1 (list[float]): φ1 = −κ(A′).
        phi2 (list[float]): φ2: workspace-boundary distance term.
        phi3 (list[float]): φ3: carriage travel barrier.
        phi4 (list[float]): φ4: carriage-to-platform distance term.
        phi5 (list[float]): φ5 = 1/σ_max(T M J⁺).
        cond_j (list[float]): κ(J), the condition number of the 3×n Jacobian J = A⁻¹B (Kotlarski et al.'s index).
        det_a (list[float]): det A (m³·…; sign changes mark parallel singularities).
    """

    phi1: list[float]
    phi2: list[float]
    phi3: list[float]
    phi4: list[float]
    phi5: list[float]
    cond_j: list[float]
    det_a: list[float]
    additional_properties: dict[str, Any] = _attrs_field(init=False, factory=dict)

    def to_dict(self) -> dict[str, Any]:
        phi1 = self.phi1

        phi2 = self.phi2

        phi3 = self.phi3

        phi4 = self.phi4

        phi5 = self.phi5

        cond_j = self.cond_j

        det_a = self.det_a

        field_dict: dict[str, Any] = {}
        field_dict.update(self.additional_properties)
        field_dict.update(
            {
                "phi1": phi1,
                "phi2": phi2,
                "phi3": phi3,
                "phi4": phi4,
                "phi5": phi5,
                "cond_j": cond_j,
                "det_a": det_a,
            }
        )

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        d = dict(src_dict)
        phi1 = cast(list[float], d.pop("phi1"))

        phi2 = cast(list[float], d.pop("phi2"))

        phi3 = cast(list[float], d.pop("phi3"))

        phi4 = cast(list[float], d.pop("phi4"))

        phi5 = cast(list[float], d.pop("phi5"))

        cond_j = cast(list[float], d.pop("cond_j"))

        det_a = cast(list[float], d.pop("det_a"))

        metric_traces = cls(
            phi1=phi1,
            phi2=phi2,
            phi3=phi3,
            phi4=phi4,
            phi5=phi5,
            cond_j=cond_j,
            det_a=det_a,
        )

        metric_traces.additional_properties = d
        return metric_traces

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
