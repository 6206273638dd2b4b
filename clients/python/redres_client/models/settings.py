from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, Self, TypeVar

from attrs import define as _attrs_define

from ..models.current_check import CurrentCheck
from ..types import UNSET, Unset

if TYPE_CHECKING:
    from ..models.ddp_options import DdpOptions
    from ..models.direct_global_options import DirectGlobalOptions
    from ..models.local_options import LocalOptions
    from ..models.weights import Weights


T = TypeVar("T", bound="Settings")


@_attrs_define
class Settings:
    """All settings of a plan or an evaluation.

    Example:
        {'c_a': 0.003, 'c_h': 25.0, 'c_j': 1e-05, 'c_r': 1.0, 'current_check': 'total', 'ddp': {'max_iterations': 100,
            'tolerance': 1e-12}, 'direct_global': {'coarse_stride': 4, 'generations': 40, 'max_evaluations': 1500,
            'population': 24, 'seed': 1, 'tolerance': 1e-09}, 'include_friction': True, 'local': {'gradient_step': 1e-05,
            'initial_ascent_steps': 20000, 'max_step': 0.0002, 'max_substeps_per_sample': 32}, 'max_condition': 1000.0,
            'min_serial_sine': 0.001, 'weights': {'c1': 0.02, 'c2': 0.95, 'c3': 0.01, 'c4': 0.005, 'c5': 0.01, 'c6': 0.005}}

    Attributes:
        weights (Weights | Unset): Weights c1..c6 of the aggregated cost φ = Σ c_k φ_k. Example: {'c1': 0.02, 'c2':
            0.95, 'c3': 0.01, 'c4': 0.005, 'c5': 0.01, 'c6': 0.005}.
        c_h (float | Unset): Gain c_H of the local scheme (ζ̇ = c_H ∇φ_local), > 0. Default: 25.0.
        c_r (float | Unset): Stage-2 tracking weight c_r (1/m²), > 0. Default: 1.0.
        c_a (float | Unset): Stage-2 acceleration weight c_a (s⁴/m²), ≥ 0. Default: 0.003.
        c_j (float | Unset): Stage-2 jerk weight c_j (s⁶/m²), ≥ 0; 0 gives the paper's cost (with the end equalities).
            Default: 1e-05.
        max_condition (float | Unset): κ(A′) above which a sample counts as parallel-singular, > 1. Default: 1000.0.
        min_serial_sine (float | Unset): |sin(βᵢ − θᵢ)| below which a sample counts as serial-singular, in [0, 1).
            Default: 0.001.
        current_check (CurrentCheck | Unset): Which currents are checked against the drives' limits.
        include_friction (bool | Unset): Whether the robot's friction currents (actuator `coulomb`, `viscous`;
            model/docs/MODEL.md §4) are part of the checked and plotted currents (the plan's
            `current_friction`). Default true; without friction in the robot it changes nothing.
            φ6 is the paper's torque metric either way. Default: True.
        direct_global (DirectGlobalOptions | Unset): Options of the direct global strategy (global search, then local
            refinement). Example: {'coarse_stride': 4, 'generations': 40, 'max_evaluations': 1500, 'population': 24, 'seed':
            1, 'tolerance': 1e-09}.
        local (LocalOptions | Unset): Options of the local (gradient projection) scheme, also stage 1 of `two_stage`.
            Example: {'gradient_step': 1e-05, 'initial_ascent_steps': 20000, 'max_step': 0.0002, 'max_substeps_per_sample':
            32}.
        ddp (DdpOptions | Unset): Options of stage 2 of `two_stage` (box-DDP). Example: {'max_iterations': 100,
            'tolerance': 1e-12}.
    """

    weights: Weights | Unset = UNSET
    c_h: float | Unset = 25.0
    c_r: float | Unset = 1.0
    c_a: float | Unset = 0.003
    c_j: float | Unset = 1e-05
    max_condition: float | Unset = 1000.0
    min_serial_sine: float | Unset = 0.001
    current_check: CurrentCheck | Unset = UNSET
    include_friction: bool | Unset = True
    direct_global: DirectGlobalOptions | Unset = UNSET
    local: LocalOptions | Unset = UNSET
    ddp: DdpOptions | Unset = UNSET

    def to_dict(self) -> dict[str, Any]:
        weights: dict[str, Any] | Unset = UNSET
        if not isinstance(self.weights, Unset):
            weights = self.weights.to_dict()

        c_h = self.c_h

        c_r = self.c_r

        c_a = self.c_a

        c_j = self.c_j

        max_condition = self.max_condition

        min_serial_sine = self.min_serial_sine

        current_check: str | Unset = UNSET
        if not isinstance(self.current_check, Unset):
            current_check = self.current_check.value

        include_friction = self.include_friction

        direct_global: dict[str, Any] | Unset = UNSET
        if not isinstance(self.direct_global, Unset):
            direct_global = self.direct_global.to_dict()

        local: dict[str, Any] | Unset = UNSET
        if not isinstance(self.local, Unset):
            local = self.local.to_dict()

        ddp: dict[str, Any] | Unset = UNSET
        if not isinstance(self.ddp, Unset):
            ddp = self.ddp.to_dict()

        field_dict: dict[str, Any] = {}

        field_dict.update({})
        if weights is not UNSET:
            field_dict["weights"] = weights
        if c_h is not UNSET:
            field_dict["c_h"] = c_h
        if c_r is not UNSET:
            field_dict["c_r"] = c_r
        if c_a is not UNSET:
            field_dict["c_a"] = c_a
        if c_j is not UNSET:
            field_dict["c_j"] = c_j
        if max_condition is not UNSET:
            field_dict["max_condition"] = max_condition
        if min_serial_sine is not UNSET:
            field_dict["min_serial_sine"] = min_serial_sine
        if current_check is not UNSET:
            field_dict["current_check"] = current_check
        if include_friction is not UNSET:
            field_dict["include_friction"] = include_friction
        if direct_global is not UNSET:
            field_dict["direct_global"] = direct_global
        if local is not UNSET:
            field_dict["local"] = local
        if ddp is not UNSET:
            field_dict["ddp"] = ddp

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        from ..models.ddp_options import DdpOptions
        from ..models.direct_global_options import DirectGlobalOptions
        from ..models.local_options import LocalOptions
        from ..models.weights import Weights

        d = dict(src_dict)
        _weights = d.pop("weights", UNSET)
        weights: Weights | Unset
        if isinstance(_weights, Unset):
            weights = UNSET
        else:
            weights = Weights.from_dict(_weights)

        c_h = d.pop("c_h", UNSET)

        c_r = d.pop("c_r", UNSET)

        c_a = d.pop("c_a", UNSET)

        c_j = d.pop("c_j", UNSET)

        max_condition = d.pop("max_condition", UNSET)

        min_serial_sine = d.pop("min_serial_sine", UNSET)

        _current_check = d.pop("current_check", UNSET)
        current_check: CurrentCheck | Unset
        if isinstance(_current_check, Unset):
            current_check = UNSET
        else:
            current_check = CurrentCheck(_current_check)

        include_friction = d.pop("include_friction", UNSET)

        _direct_global = d.pop("direct_global", UNSET)
        direct_global: DirectGlobalOptions | Unset
        if isinstance(_direct_global, Unset):
            direct_global = UNSET
        else:
            direct_global = DirectGlobalOptions.from_dict(_direct_global)

        _local = d.pop("local", UNSET)
        local: LocalOptions | Unset
        if isinstance(_local, Unset):
            local = UNSET
        else:
            local = LocalOptions.from_dict(_local)

        _ddp = d.pop("ddp", UNSET)
        ddp: DdpOptions | Unset
        if isinstance(_ddp, Unset):
            ddp = UNSET
        else:
            ddp = DdpOptions.from_dict(_ddp)

        settings = cls(
            weights=weights,
            c_h=c_h,
            c_r=c_r,
            c_a=c_a,
            c_j=c_j,
            max_condition=max_condition,
            min_serial_sine=min_serial_sine,
            current_check=current_check,
            include_friction=include_friction,
            direct_global=direct_global,
            local=local,
            ddp=ddp,
        )

        return settings
