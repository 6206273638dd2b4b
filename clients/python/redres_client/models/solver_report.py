from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, Self, TypeVar, cast

from attrs import define as _attrs_define
from attrs import field as _attrs_field

from ..models.solver_status import SolverStatus
from ..types import UNSET, Unset

if TYPE_CHECKING:
    from ..models.candidate import Candidate
    from ..models.stage_report import StageReport


T = TypeVar("T", bound="SolverReport")


@_attrs_define
class SolverReport:
    """Solver report carried by every plan.

    Attributes:
        status (SolverStatus): How a solver (or one stage of it) ended. Non-convergence is a result, not an error.
        iterations (int): Iterations of the outer method.
        evaluations (int): Objective evaluations in total.
        wall_time_s (float): Wall time of the whole solve, including the final evaluation (s).
        substeps (int | None | Unset): Local and two-stage: integration sub-steps in total.
        x (list[float] | None | Unset): Direct global: the optimum [ζ₁ᴵ, ζ₂ᴵ, ζ₃ᴵ, ζ₁ᶠ, ζ₂ᶠ, ζ₃ᶠ] (m).
        stage1 (None | StageReport | Unset):
        stage2 (None | StageReport | Unset):
        message (None | str | Unset): Free text.
        candidates (list[Candidate] | None | Unset): `auto` only: every strategy it ran, in order, and how each plan
            ranked; the plan is
            the winner's.
    """

    status: SolverStatus
    iterations: int
    evaluations: int
    wall_time_s: float
    substeps: int | None | Unset = UNSET
    x: list[float] | None | Unset = UNSET
    stage1: None | StageReport | Unset = UNSET
    stage2: None | StageReport | Unset = UNSET
    message: None | str | Unset = UNSET
    candidates: list[Candidate] | None | Unset = UNSET
    additional_properties: dict[str, Any] = _attrs_field(init=False, factory=dict)

    def to_dict(self) -> dict[str, Any]:
        from ..models.stage_report import StageReport

        status = self.status.value

        iterations = self.iterations

        evaluations = self.evaluations

        wall_time_s = self.wall_time_s

        substeps: int | None | Unset
        if isinstance(self.substeps, Unset):
            substeps = UNSET
        else:
            substeps = self.substeps

        x: list[float] | None | Unset
        if isinstance(self.x, Unset):
            x = UNSET
        elif isinstance(self.x, list):
            x = self.x

        else:
            x = self.x

        stage1: dict[str, Any] | None | Unset
        if isinstance(self.stage1, Unset):
            stage1 = UNSET
        elif isinstance(self.stage1, StageReport):
            stage1 = self.stage1.to_dict()
        else:
            stage1 = self.stage1

        stage2: dict[str, Any] | None | Unset
        if isinstance(self.stage2, Unset):
            stage2 = UNSET
        elif isinstance(self.stage2, StageReport):
            stage2 = self.stage2.to_dict()
        else:
            stage2 = self.stage2

        message: None | str | Unset
        if isinstance(self.message, Unset):
            message = UNSET
        else:
            message = self.message

        candidates: list[dict[str, Any]] | None | Unset
        if isinstance(self.candidates, Unset):
            candidates = UNSET
        elif isinstance(self.candidates, list):
            candidates = []
            for candidates_type_0_item_data in self.candidates:
                candidates_type_0_item = candidates_type_0_item_data.to_dict()
                candidates.append(candidates_type_0_item)

        else:
            candidates = self.candidates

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
        if x is not UNSET:
            field_dict["x"] = x
        if stage1 is not UNSET:
            field_dict["stage1"] = stage1
        if stage2 is not UNSET:
            field_dict["stage2"] = stage2
        if message is not UNSET:
            field_dict["message"] = message
        if candidates is not UNSET:
            field_dict["candidates"] = candidates

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        from ..models.candidate import Candidate
        from ..models.stage_report import StageReport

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

        def _parse_x(data: object) -> list[float] | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            try:
                if not isinstance(data, list):
                    raise TypeError()
                x_type_0 = cast(list[float], data)

                return x_type_0
            except (TypeError, ValueError, AttributeError, KeyError):
                pass
            return cast(list[float] | None | Unset, data)

        x = _parse_x(d.pop("x", UNSET))

        def _parse_stage1(data: object) -> None | StageReport | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            try:
                if not isinstance(data, dict):
                    raise TypeError()
                stage1_type_1 = StageReport.from_dict(data)

                return stage1_type_1
            except (TypeError, ValueError, AttributeError, KeyError):
                pass
            return cast(None | StageReport | Unset, data)

        stage1 = _parse_stage1(d.pop("stage1", UNSET))

        def _parse_stage2(data: object) -> None | StageReport | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            try:
                if not isinstance(data, dict):
                    raise TypeError()
                stage2_type_1 = StageReport.from_dict(data)

                return stage2_type_1
            except (TypeError, ValueError, AttributeError, KeyError):
                pass
            return cast(None | StageReport | Unset, data)

        stage2 = _parse_stage2(d.pop("stage2", UNSET))

        def _parse_message(data: object) -> None | str | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(None | str | Unset, data)

        message = _parse_message(d.pop("message", UNSET))

        def _parse_candidates(data: object) -> list[Candidate] | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            try:
                if not isinstance(data, list):
                    raise TypeError()
                candidates_type_0 = []
                _candidates_type_0 = data
                for candidates_type_0_item_data in _candidates_type_0:
                    candidates_type_0_item = Candidate.from_dict(candidates_type_0_item_data)

                    candidates_type_0.append(candidates_type_0_item)

                return candidates_type_0
            except (TypeError, ValueError, AttributeError, KeyError):
                pass
            return cast(list[Candidate] | None | Unset, data)

        candidates = _parse_candidates(d.pop("candidates", UNSET))

        solver_report = cls(
            status=status,
            iterations=iterations,
            evaluations=evaluations,
            wall_time_s=wall_time_s,
            substeps=substeps,
            x=x,
            stage1=stage1,
            stage2=stage2,
            message=message,
            candidates=candidates,
        )

        solver_report.additional_properties = d
        return solver_report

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
