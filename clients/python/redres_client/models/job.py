from __future__ import annotations

import datetime
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, Self, TypeVar, cast
from uuid import UUID

from attrs import define as _attrs_define
from attrs import field as _attrs_field

from ..models.job_status import JobStatus
from ..models.strategy import Strategy
from ..types import UNSET, Unset

if TYPE_CHECKING:
    from ..models.approval import Approval
    from ..models.execution_start import ExecutionStart
    from ..models.job_error import JobError


T = TypeVar("T", bound="Job")


@_attrs_define
class Job:
    """A job as `GET /v1/jobs/{id}` returns it.

    Example:
        {'created_at': '2026-12-15T01:00:00Z', 'eta_s': 3.1, 'id': '01937a4e-8f1c-7cc2-9b5e-2f0f6f1e0a11', 'progress':
            0.42, 'started_at': '2026-12-15T01:00:01Z', 'status': 'running', 'strategy': 'two_stage'}

    Attributes:
        id (UUID): Job id.
        status (JobStatus): A job's lifecycle state.
        progress (float): Progress of the solve in `[0, 1]` (1 once succeeded). It never decreases: a cancelled
            job keeps the progress it had reached, and a job restarted after a lost worker shows the
            furthest any attempt got.
        strategy (Strategy): Which strategy produced a plan.
        created_at (datetime.datetime): When the job was accepted.
        eta_s (float | None | Unset): Estimated time left (s) while the job runs, where the solver can give one: the
            elapsed
            time of the attempt times (1 − p)/p, p being the used fraction of the solver's budget
            (direct_global: cost evaluations out of `max_evaluations`; local and two_stage: task
            samples integrated), at most the time to the job's time limit. `null` for
            non_redundant, before 1 % of the budget, on a replica that is not running the job, and
            once finished. A solve that converges before its budget is used ends sooner.
        started_at (datetime.datetime | None | Unset): When a worker last started it.
        finished_at (datetime.datetime | None | Unset): When it reached a terminal state.
        error (JobError | None | Unset):
        feasible (bool | None | Unset): Whether the plan is feasible (once succeeded).
        approval (Approval | None | Unset):
        attempts (int | Unset): How many times a worker started it (more than 1 after a crash or a lost lease).
        study_id (None | Unset | UUID): The study this job is a child of (`GET /v1/studies/{id}`); absent for a job
            submitted
            on its own.
        execution (ExecutionStart | None | Unset):
    """

    id: UUID
    status: JobStatus
    progress: float
    strategy: Strategy
    created_at: datetime.datetime
    eta_s: float | None | Unset = UNSET
    started_at: datetime.datetime | None | Unset = UNSET
    finished_at: datetime.datetime | None | Unset = UNSET
    error: JobError | None | Unset = UNSET
    feasible: bool | None | Unset = UNSET
    approval: Approval | None | Unset = UNSET
    attempts: int | Unset = UNSET
    study_id: None | Unset | UUID = UNSET
    execution: ExecutionStart | None | Unset = UNSET
    additional_properties: dict[str, Any] = _attrs_field(init=False, factory=dict)

    def to_dict(self) -> dict[str, Any]:
        from ..models.approval import Approval
        from ..models.execution_start import ExecutionStart
        from ..models.job_error import JobError

        id = str(self.id)

        status = self.status.value

        progress = self.progress

        strategy = self.strategy.value

        created_at = self.created_at.isoformat()

        eta_s: float | None | Unset
        if isinstance(self.eta_s, Unset):
            eta_s = UNSET
        else:
            eta_s = self.eta_s

        started_at: None | str | Unset
        if isinstance(self.started_at, Unset):
            started_at = UNSET
        elif isinstance(self.started_at, datetime.datetime):
            started_at = self.started_at.isoformat()
        else:
            started_at = self.started_at

        finished_at: None | str | Unset
        if isinstance(self.finished_at, Unset):
            finished_at = UNSET
        elif isinstance(self.finished_at, datetime.datetime):
            finished_at = self.finished_at.isoformat()
        else:
            finished_at = self.finished_at

        error: dict[str, Any] | None | Unset
        if isinstance(self.error, Unset):
            error = UNSET
        elif isinstance(self.error, JobError):
            error = self.error.to_dict()
        else:
            error = self.error

        feasible: bool | None | Unset
        if isinstance(self.feasible, Unset):
            feasible = UNSET
        else:
            feasible = self.feasible

        approval: dict[str, Any] | None | Unset
        if isinstance(self.approval, Unset):
            approval = UNSET
        elif isinstance(self.approval, Approval):
            approval = self.approval.to_dict()
        else:
            approval = self.approval

        attempts = self.attempts

        study_id: None | str | Unset
        if isinstance(self.study_id, Unset):
            study_id = UNSET
        elif isinstance(self.study_id, UUID):
            study_id = str(self.study_id)
        else:
            study_id = self.study_id

        execution: dict[str, Any] | None | Unset
        if isinstance(self.execution, Unset):
            execution = UNSET
        elif isinstance(self.execution, ExecutionStart):
            execution = self.execution.to_dict()
        else:
            execution = self.execution

        field_dict: dict[str, Any] = {}
        field_dict.update(self.additional_properties)
        field_dict.update(
            {
                "id": id,
                "status": status,
                "progress": progress,
                "strategy": strategy,
                "created_at": created_at,
            }
        )
        if eta_s is not UNSET:
            field_dict["eta_s"] = eta_s
        if started_at is not UNSET:
            field_dict["started_at"] = started_at
        if finished_at is not UNSET:
            field_dict["finished_at"] = finished_at
        if error is not UNSET:
            field_dict["error"] = error
        if feasible is not UNSET:
            field_dict["feasible"] = feasible
        if approval is not UNSET:
            field_dict["approval"] = approval
        if attempts is not UNSET:
            field_dict["attempts"] = attempts
        if study_id is not UNSET:
            field_dict["study_id"] = study_id
        if execution is not UNSET:
            field_dict["execution"] = execution

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        from ..models.approval import Approval
        from ..models.execution_start import ExecutionStart
        from ..models.job_error import JobError

        d = dict(src_dict)
        id = UUID(d.pop("id"))

        status = JobStatus(d.pop("status"))

        progress = d.pop("progress")

        strategy = Strategy(d.pop("strategy"))

        created_at = datetime.datetime.fromisoformat(d.pop("created_at"))

        def _parse_eta_s(data: object) -> float | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(float | None | Unset, data)

        eta_s = _parse_eta_s(d.pop("eta_s", UNSET))

        def _parse_started_at(data: object) -> datetime.datetime | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            try:
                if not isinstance(data, str):
                    raise TypeError()
                started_at_type_0 = datetime.datetime.fromisoformat(data)

                return started_at_type_0
            except (TypeError, ValueError, AttributeError, KeyError):
                pass
            return cast(datetime.datetime | None | Unset, data)

        started_at = _parse_started_at(d.pop("started_at", UNSET))

        def _parse_finished_at(data: object) -> datetime.datetime | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            try:
                if not isinstance(data, str):
                    raise TypeError()
                finished_at_type_0 = datetime.datetime.fromisoformat(data)

                return finished_at_type_0
            except (TypeError, ValueError, AttributeError, KeyError):
                pass
            return cast(datetime.datetime | None | Unset, data)

        finished_at = _parse_finished_at(d.pop("finished_at", UNSET))

        def _parse_error(data: object) -> JobError | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            try:
                if not isinstance(data, dict):
                    raise TypeError()
                error_type_1 = JobError.from_dict(data)

                return error_type_1
            except (TypeError, ValueError, AttributeError, KeyError):
                pass
            return cast(JobError | None | Unset, data)

        error = _parse_error(d.pop("error", UNSET))

        def _parse_feasible(data: object) -> bool | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            return cast(bool | None | Unset, data)

        feasible = _parse_feasible(d.pop("feasible", UNSET))

        def _parse_approval(data: object) -> Approval | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            try:
                if not isinstance(data, dict):
                    raise TypeError()
                approval_type_1 = Approval.from_dict(data)

                return approval_type_1
            except (TypeError, ValueError, AttributeError, KeyError):
                pass
            return cast(Approval | None | Unset, data)

        approval = _parse_approval(d.pop("approval", UNSET))

        attempts = d.pop("attempts", UNSET)

        def _parse_study_id(data: object) -> None | Unset | UUID:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            try:
                if not isinstance(data, str):
                    raise TypeError()
                study_id_type_0 = UUID(data)

                return study_id_type_0
            except (TypeError, ValueError, AttributeError, KeyError):
                pass
            return cast(None | Unset | UUID, data)

        study_id = _parse_study_id(d.pop("study_id", UNSET))

        def _parse_execution(data: object) -> ExecutionStart | None | Unset:
            if data is None:
                return data
            if isinstance(data, Unset):
                return data
            try:
                if not isinstance(data, dict):
                    raise TypeError()
                execution_type_1 = ExecutionStart.from_dict(data)

                return execution_type_1
            except (TypeError, ValueError, AttributeError, KeyError):
                pass
            return cast(ExecutionStart | None | Unset, data)

        execution = _parse_execution(d.pop("execution", UNSET))

        job = cls(
            id=id,
            status=status,
            progress=progress,
            strategy=strategy,
            created_at=created_at,
            eta_s=eta_s,
            started_at=started_at,
            finished_at=finished_at,
            error=error,
            feasible=feasible,
            approval=approval,
            attempts=attempts,
            study_id=study_id,
            execution=execution,
        )

        job.additional_properties = d
        return job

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
