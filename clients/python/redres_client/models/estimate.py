from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Self, TypeVar

from attrs import define as _attrs_define
from attrs import field as _attrs_field

T = TypeVar("T", bound="Estimate")


@_attrs_define
class Estimate:
    """One fitted parameter.

    Attributes:
        name (str): The parameter: a robot-document path (`chains[0].revolute_actuator.coulomb`) or, for
            an inertial base parameter, the combination of standard parameters it stands for.
        unit (str): Unit of the value.
        nominal (float): Value in the given robot.
        estimate (float): Fitted value.
        std_error (float): Standard error of the estimate (same unit).
        poorly_excited (bool): The relative standard error exceeds [`POORLY_EXCITED`]: the records excite it poorly.
    """

    name: str
    unit: str
    nominal: float
    estimate: float
    std_error: float
    poorly_excited: bool
    additional_properties: dict[str, Any] = _attrs_field(init=False, factory=dict)

    def to_dict(self) -> dict[str, Any]:
        name = self.name

        unit = self.unit

        nominal = self.nominal

        estimate = self.estimate

        std_error = self.std_error

        poorly_excited = self.poorly_excited

        field_dict: dict[str, Any] = {}
        field_dict.update(self.additional_properties)
        field_dict.update(
            {
                "name": name,
                "unit": unit,
                "nominal": nominal,
                "estimate": estimate,
                "std_error": std_error,
                "poorly_excited": poorly_excited,
            }
        )

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        d = dict(src_dict)
        name = d.pop("name")

        unit = d.pop("unit")

        nominal = d.pop("nominal")

        estimate = d.pop("estimate")

        std_error = d.pop("std_error")

        poorly_excited = d.pop("poorly_excited")

        estimate = cls(
            name=name,
            unit=unit,
            nominal=nominal,
            estimate=estimate,
            std_error=std_error,
            poorly_excited=poorly_excited,
        )

        estimate.additional_properties = d
        return estimate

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
