from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Self, TypeVar, cast

from attrs import define as _attrs_define

from ..types import UNSET, Unset

T = TypeVar("T", bound="LocalOptions")


@_attrs_define
class LocalOptions:
    """Options of the local (gradient projection) scheme, also stage 1 of `two_stage`.

    Example:
        {'gradient_step': 1e-05, 'initial_ascent_steps': 20000, 'max_step': 0.0002, 'max_substeps_per_sample': 32}

    Attributes:
        max_step (float | Unset): Largest carriage motion of one integration sub-step (m), > 0. Default: 0.0002.
        max_substeps_per_sample (int | Unset): Cap on sub-steps per sample period, 1 to 10 000 000: with `max_step` a
            rate limit on
            the carriages (at most `max_step` × this per sample); where it binds, the rest of that
            sample's flow is dropped. The default task needs at most 16. Default: 32.
        gradient_step (float | Unset): Ignored since the local scheme's derivatives are exact (m); still validated, in
            (0, 0.01). Default: 1e-05.
        zeta0 (list[float] | None | Unset): ζ(t₀) (m); default: the maximiser of φ_local at t₀ with the task at rest.
        initial_ascent_steps (int | Unset): Sub-steps of the gradient ascent that finds ζ(t₀) when `zeta0` is absent, 1
            to
            10 000 000. Default: 20000.
    """

    max_step: float | Unset = 0.0002
    max_substeps_per_sample: int | Unset = 32
    gradient_step: float | Unset = 1e-05
    zeta0: list[float] | None | Unset = UNSET
    initial_ascent_steps: int | Unset = 20000

    def to_dict(self) -> dict[str, Any]:
        max_step = self.max_step

        max_substeps_per_sample = self.max_substeps_per_sample

        gradient_step = self.gradient_step

        zeta0: list[float] | None | Unset
        if isinstance(self.zeta0, Unset):
            zeta0 = UNSET
        elif isinstance(self.zeta0, list):
            zeta0 = self.zeta0

        else:
            zeta0 = self.zeta0

        initial_ascent_steps = self.initial_ascent_steps

        field_dict: dict[str, Any] = {}

        field_dict.update({})
        if max_step is not UNSET:
            field_dict["max_step"] = max_step
        if max_substeps_per_sample is not UNSET:
            field_dict["max_substeps_per_sample"] = max_substeps_per_sample
        if gradient_step is not UNSET:
            field_dict["gradient_step"] = gradient_step
        if zeta0 is not UNSET:
            field_dict["zeta0"] = zeta0
        if initial_ascent_steps is not UNSET:
            field_dict["initial_ascent_steps"] = initial_ascent_steps

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        d = dict(src_dict)
        max_step = d.pop("max_step", UNSET)

        max_substeps_per_sample = d.pop("max_substeps_per_sample", UNSET)

        gradient_step = d.pop("gradient_step", UNSET)

        def _parse_zeta0(data: object) -> list[float] | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            try:
                if not isinstance(data, list):
                    raise TypeError()
                zeta0_type_0 = cast(list[float], data)

                return zeta0_type_0
            except (TypeError, ValueError, AttributeError, KeyError):
                pass
            return cast(list[float] | None | Unset, data)

        zeta0 = _parse_zeta0(d.pop("zeta0", UNSET))

        initial_ascent_steps = d.pop("initial_ascent_steps", UNSET)

        local_options = cls(
            max_step=max_step,
            max_substeps_per_sample=max_substeps_per_sample,
            gradient_step=gradient_step,
            zeta0=zeta0,
            initial_ascent_steps=initial_ascent_steps,
        )

        return local_options
