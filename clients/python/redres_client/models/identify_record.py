from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, Self, TypeVar, cast

from attrs import define as _attrs_define
from attrs import field as _attrs_field

from ..types import UNSET, Unset

if TYPE_CHECKING:
    from ..models.drive_samples import DriveSamples


T = TypeVar("T", bound="IdentifyRecord")


@_attrs_define
class IdentifyRecord:
    """One record of [`IdentifyRequest`]: a stored execution record, of which `id` and `samples`
    are read (its other fields are ignored, so a record from `GET /v1/jobs/{id}/executions` goes
    in as it is).

        Example:
            {'id': '01937a4e-8f1c-7cc2-9b5e-2f0f6f1e0a12', 'samples': [{'current': [0.3, 0.31], 'input': 4, 'position':
                [0.0, 1e-05], 't': [0.0, 0.005]}]}

        Attributes:
            samples (list[DriveSamples]): Measured samples per drive.
            id (None | str | Unset): A name for the report (the record's id).
    """

    samples: list[DriveSamples]
    id: None | str | Unset = UNSET
    additional_properties: dict[str, Any] = _attrs_field(init=False, factory=dict)

    def to_dict(self) -> dict[str, Any]:
        samples = []
        for samples_item_data in self.samples:
            samples_item = samples_item_data.to_dict()
            samples.append(samples_item)

        id: None | str | Unset
        if isinstance(self.id, Unset):
            id = UNSET
        else:
            id = self.id

        field_dict: dict[str, Any] = {}
        field_dict.update(self.additional_properties)
        field_dict.update(
            {
                "samples": samples,
            }
        )
        if id is not UNSET:
            field_dict["id"] = id

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        from ..models.drive_samples import DriveSamples

        d = dict(src_dict)
        samples = []
        _samples = d.pop("samples")
        for samples_item_data in _samples:
            samples_item = DriveSamples.from_dict(samples_item_data)

            samples.append(samples_item)

        def _parse_id(data: object) -> None | str | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(None | str | Unset, data)

        id = _parse_id(d.pop("id", UNSET))

        identify_record = cls(
            samples=samples,
            id=id,
        )

        identify_record.additional_properties = d
        return identify_record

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
