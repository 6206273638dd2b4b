from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Self, TypeVar, cast

from attrs import define as _attrs_define
from attrs import field as _attrs_field

T = TypeVar("T", bound="MetricSummary")


@_attrs_define
class MetricSummary:
    """The task-level aggregates that enter the cost (MODEL.md §5): means of φ1..φ5, and φ6.

    Attributes:
        phi1 (float): Mean of φ1 over the samples (null if −∞).
        phi2 (float): Mean of φ2.
        phi3 (float): Mean of φ3.
        phi4 (float): Mean of φ4.
        phi5 (float): Mean of φ5.
        phi6 (float): φ6 = −max |τ| over samples and inputs.
        max_cond_a (float): Worst (largest) κ(A′) over the task.
        max_current (list[float]): Largest |current| (mechanism + rotor) per input over the task (A).
        rms_current (list[float]): RMS current (mechanism + rotor) per input over the task (A).
    """

    phi1: float
    phi2: float
    phi3: float
    phi4: float
    phi5: float
    phi6: float
    max_cond_a: float
    max_current: list[float]
    rms_current: list[float]
    additional_properties: dict[str, Any] = _attrs_field(init=False, factory=dict)

    def to_dict(self) -> dict[str, Any]:
        phi1 = self.phi1

        phi2 = self.phi2

        phi3 = self.phi3

        phi4 = self.phi4

        phi5 = self.phi5

        phi6 = self.phi6

        max_cond_a = self.max_cond_a

        max_current = self.max_current

        rms_current = self.rms_current

        field_dict: dict[str, Any] = {}
        field_dict.update(self.additional_properties)
        field_dict.update(
            {
                "phi1": phi1,
                "phi2": phi2,
                "phi3": phi3,
                "phi4": phi4,
                "phi5": phi5,
                "phi6": phi6,
                "max_cond_a": max_cond_a,
                "max_current": max_current,
                "rms_current": rms_current,
            }
        )

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        d = dict(src_dict)
        phi1 = d.pop("phi1")

        phi2 = d.pop("phi2")

        phi3 = d.pop("phi3")

        phi4 = d.pop("phi4")

        phi5 = d.pop("phi5")

        phi6 = d.pop("phi6")

        max_cond_a = d.pop("max_cond_a")

        max_current = cast(list[float], d.pop("max_current"))

        rms_current = cast(list[float], d.pop("rms_current"))

        metric_summary = cls(
            phi1=phi1,
            phi2=phi2,
            phi3=phi3,
            phi4=phi4,
            phi5=phi5,
            phi6=phi6,
            max_cond_a=max_cond_a,
            max_current=max_current,
            rms_current=rms_current,
        )

        metric_summary.additional_properties = d
        return metric_summary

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
