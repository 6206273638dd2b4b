from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Self, TypeVar, cast

from attrs import define as _attrs_define
from attrs import field as _attrs_field

from ..models.solver_status import SolverStatus
from ..types import UNSET, Unset

T = TypeVar("T", bound="StageReport")


@_attrs_define
class StageReport:
    """Report of one stage of a two-stage solve.

    Attributes:
        status (SolverStatus): How a solver (or one stage of it) ended. Non-convergence is a result, not an error.
        iterations (int): Iterations (stage 1: samples integrated; stage 2: DDP iterations, max over carriages).
        evaluations (int): Objective evaluations (stage 1: φ_local evaluations; stage 2: cost evaluations).
        wall_time_s (float): Wall time of the stage (s).
        substeps (int | None | Unset): Stage 1 only: integration sub-steps in total.
        message (None | str | Unset): Free text (e.g. which carriage stalled).
    """

    status: SolverStatus
    iterations: int
    evaluations: int
    wall_time_s: float
    substeps: int | None | Unset = UNSET
    message: None | str | Unset = UNSET
    additional_properties: dict[str, Any] = _attrs_field(init=False, factory=dict)

    def to_dict(self) -> dict[str, Any]:
        status = self.status.value

        iterations = self.iterations

        evaluations = self.evaluations

        wall_time_s = self.wall_time_s

        substeps: int | None | Unset
        if isinstance(self.substeps, Unset):
            substeps = UNSET
        else:
            substeps = self.substeps

        message: None | str | Unset
        if isinstance(self.message, Unset):
            message = UNSET
        else:
            message = self.message

        field_dict: dict[str, Any] = {}
        field_dict.update(self.additional_properties)
        field_dict.update(
            {
                "status": status,
                "iterations": iterations,
                "evaluations": evaluations,
                "wall_time_s": wall_time_s,
            }
        )
        if substeps is not UNSET:
            field_dict["substeps"] = substeps
        if message is not UNSET:
            field_dict["message"] = message

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        d = dict(src_dict)
        status = SolverStatus(d.pop("status"))

        iterations = d.pop("iterations")

        evaluations = d.pop("evaluations")

        wall_time_s = d.pop("wall_time_s")

        def _parse_substeps(data: object) -> int | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(int | None | Unset, data)

        substeps = _parse_substeps(d.pop("substeps", UNSET))

        def _parse_message(data: object) -> None | str | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(None | str | Unset, data)

        message = _parse_message(d.pop("message", UNSET))

        stage_report = cls(
            status=status,
            iterations=iterations,
            evaluations=evaluations,
            wall_time_s=wall_time_s,
            substeps=substeps,
            message=message,
        )

        stage_report.additional_properties = d
        return stage_report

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
