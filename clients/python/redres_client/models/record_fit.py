from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Self, TypeVar, cast

from attrs import define as _attrs_define
from attrs import field as _attrs_field

T = TypeVar("T", bound="RecordFit")


@_attrs_define
class RecordFit:
    """Fit quality on one record.

    Attributes:
        name (str): The record's name.
        fitted (bool): Whether the fit used it (`false`: a check record, unseen by the fit).
        samples (int): Samples compared (the window's edges left out).
        rms_before (list[float]): RMS of measured − predicted current per input θ₁..ζ₃ (A), with the given robot; the
            measured current low-passed as the positions are (the window's bandwidth).
        rms_after (list[float]): The same with the calibrated robot (A).
        rms_high (list[float]): RMS of the measured current above that bandwidth, per input (A): noise, quantisation
            and the loops' ringing, which no model of the mechanism predicts.
        rms_after_raw (list[float]): RMS of the measured current as recorded less the calibrated robot's prediction at
            each
            sample (neither low-passed), per input (A): what an overlay of the two shows; at best
            the noise.
    """

    name: str
    fitted: bool
    samples: int
    rms_before: list[float]
    rms_after: list[float]
    rms_high: list[float]
    rms_after_raw: list[float]
    additional_properties: dict[str, Any] = _attrs_field(init=False, factory=dict)

    def to_dict(self) -> dict[str, Any]:
        name = self.name

        fitted = self.fitted

        samples = self.samples

        rms_before = self.rms_before

        rms_after = self.rms_after

        rms_high = self.rms_high

        rms_after_raw = self.rms_after_raw

        field_dict: dict[str, Any] = {}
        field_dict.update(self.additional_properties)
        field_dict.update(
            {
                "name": name,
                "fitted": fitted,
                "samples": samples,
                "rms_before": rms_before,
                "rms_after": rms_after,
                "rms_high": rms_high,
                "rms_after_raw": rms_after_raw,
            }
        )

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        d = dict(src_dict)
        name = d.pop("name")

        fitted = d.pop("fitted")

        samples = d.pop("samples")

        rms_before = cast(list[float], d.pop("rms_before"))

        rms_after = cast(list[float], d.pop("rms_after"))

        rms_high = cast(list[float], d.pop("rms_high"))

        rms_after_raw = cast(list[float], d.pop("rms_after_raw"))

        record_fit = cls(
            name=name,
            fitted=fitted,
            samples=samples,
            rms_before=rms_before,
            rms_after=rms_after,
            rms_high=rms_high,
            rms_after_raw=rms_after_raw,
        )

        record_fit.additional_properties = d
        return record_fit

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
