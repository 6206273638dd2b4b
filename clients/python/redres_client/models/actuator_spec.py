from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Self, TypeVar, cast

from attrs import define as _attrs_define

from ..types import UNSET, Unset

T = TypeVar("T", bound="ActuatorSpec")


@_attrs_define
class ActuatorSpec:
    """One actuator (motor + gearhead, and for a carriage the ball screw).

    Example:
        {'current_continuous': 5.0, 'current_peak': 10.0, 'efficiency': 0.91, 'gear_ratio': 3.5, 'rotor_inertia':
            0.0001, 'screw_lead': 0.01, 'torque_constant': 0.0534}

    Attributes:
        gear_ratio (float): Gear ratio N (motor turns per output turn), > 0.
        efficiency (float): Gearhead efficiency η in (0, 1].
        torque_constant (float): Motor torque constant k_t (N·m/A), > 0.
        current_continuous (float): Drive continuous current limit (A), > 0.
        current_peak (float): Drive peak current limit (A), ≥ `current_continuous`.
        screw_lead (float | None | Unset): Ball-screw lead K (m per turn), prismatic actuators only, > 0.
        rotor_inertia (float | None | Unset): Rotor inertia (kg·m²), ≥ 0; absent = no rotor term.
        velocity_max (float | None | Unset): Largest joint rate |q̇| the drive may be asked for (rad/s for θ, m/s for ζ:
            the motor's
            speed limit over the transmission), > 0; absent = no limit.
        acceleration_max (float | None | Unset): Largest joint acceleration |q̈| (rad/s² for θ, m/s² for ζ), > 0; absent
            = no limit.
        coulomb (float | None | Unset): Coulomb friction as motor current (A), ≥ 0: the current term
            coulomb·tanh(q̇/v_s)
            (model/docs/MODEL.md §4); absent = 0.
        viscous (float | None | Unset): Viscous friction as motor current per joint rate (A per rad/s for θ, A per m/s
            for ζ),
            ≥ 0: the current term viscous·q̇; absent = 0.
        friction_smoothing (float | None | Unset): Smoothing rate v_s of the Coulomb term (rad/s for θ, m/s for ζ), > 0;
            absent = the
            joint rate of one motor revolution per minute, (2π/60)/(N·2π/K) for a screw,
            (2π/60)/N for a revolute ([`DEFAULT_FRICTION_SMOOTHING_RPM`]).
    """

    gear_ratio: float
    efficiency: float
    torque_constant: float
    current_continuous: float
    current_peak: float
    screw_lead: float | None | Unset = UNSET
    rotor_inertia: float | None | Unset = UNSET
    velocity_max: float | None | Unset = UNSET
    acceleration_max: float | None | Unset = UNSET
    coulomb: float | None | Unset = UNSET
    viscous: float | None | Unset = UNSET
    friction_smoothing: float | None | Unset = UNSET

    def to_dict(self) -> dict[str, Any]:
        gear_ratio = self.gear_ratio

        efficiency = self.efficiency

        torque_constant = self.torque_constant

        current_continuous = self.current_continuous

        current_peak = self.current_peak

        screw_lead: float | None | Unset
        if isinstance(self.screw_lead, Unset):
            screw_lead = UNSET
        else:
            screw_lead = self.screw_lead

        rotor_inertia: float | None | Unset
        if isinstance(self.rotor_inertia, Unset):
            rotor_inertia = UNSET
        else:
            rotor_inertia = self.rotor_inertia

        velocity_max: float | None | Unset
        if isinstance(self.velocity_max, Unset):
            velocity_max = UNSET
        else:
            velocity_max = self.velocity_max

        acceleration_max: float | None | Unset
        if isinstance(self.acceleration_max, Unset):
            acceleration_max = UNSET
        else:
            acceleration_max = self.acceleration_max

        coulomb: float | None | Unset
        if isinstance(self.coulomb, Unset):
            coulomb = UNSET
        else:
            coulomb = self.coulomb

        viscous: float | None | Unset
        if isinstance(self.viscous, Unset):
            viscous = UNSET
        else:
            viscous = self.viscous

        friction_smoothing: float | None | Unset
        if isinstance(self.friction_smoothing, Unset):
            friction_smoothing = UNSET
        else:
            friction_smoothing = self.friction_smoothing

        field_dict: dict[str, Any] = {}

        field_dict.update(
            {
                "gear_ratio": gear_ratio,
                "efficiency": efficiency,
                "torque_constant": torque_constant,
                "current_continuous": current_continuous,
                "current_peak": current_peak,
            }
        )
        if screw_lead is not UNSET:
            field_dict["screw_lead"] = screw_lead
        if rotor_inertia is not UNSET:
            field_dict["rotor_inertia"] = rotor_inertia
        if velocity_max is not UNSET:
            field_dict["velocity_max"] = velocity_max
        if acceleration_max is not UNSET:
            field_dict["acceleration_max"] = acceleration_max
        if coulomb is not UNSET:
            field_dict["coulomb"] = coulomb
        if viscous is not UNSET:
            field_dict["viscous"] = viscous
        if friction_smoothing is not UNSET:
            field_dict["friction_smoothing"] = friction_smoothing

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        d = dict(src_dict)
        gear_ratio = d.pop("gear_ratio")

        efficiency = d.pop("efficiency")

        torque_constant = d.pop("torque_constant")

        current_continuous = d.pop("current_continuous")

        current_peak = d.pop("current_peak")

        def _parse_screw_lead(data: object) -> float | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(float | None | Unset, data)

        screw_lead = _parse_screw_lead(d.pop("screw_lead", UNSET))

        def _parse_rotor_inertia(data: object) -> float | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(float | None | Unset, data)

        rotor_inertia = _parse_rotor_inertia(d.pop("rotor_inertia", UNSET))

        def _parse_velocity_max(data: object) -> float | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(float | None | Unset, data)

        velocity_max = _parse_velocity_max(d.pop("velocity_max", UNSET))

        def _parse_acceleration_max(data: object) -> float | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(float | None | Unset, data)

        acceleration_max = _parse_acceleration_max(d.pop("acceleration_max", UNSET))

        def _parse_coulomb(data: object) -> float | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(float | None | Unset, data)

        coulomb = _parse_coulomb(d.pop("coulomb", UNSET))

        def _parse_viscous(data: object) -> float | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(float | None | Unset, data)

        viscous = _parse_viscous(d.pop("viscous", UNSET))

        def _parse_friction_smoothing(data: object) -> float | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(float | None | Unset, data)

        friction_smoothing = _parse_friction_smoothing(d.pop("friction_smoothing", UNSET))

        actuator_spec = cls(
            gear_ratio=gear_ratio,
            efficiency=efficiency,
            torque_constant=torque_constant,
            current_continuous=current_continuous,
            current_peak=current_peak,
            screw_lead=screw_lead,
            rotor_inertia=rotor_inertia,
            velocity_max=velocity_max,
            acceleration_max=acceleration_max,
            coulomb=coulomb,
            viscous=viscous,
            friction_smoothing=friction_smoothing,
        )

        return actuator_spec
