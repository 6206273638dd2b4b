"""The lab helper: submit, wait (with a progress bar), fetch the plan as numpy arrays, evaluate,
cancel, approve — over the generated client ``redres_client``, sync (:class:`Redres`) and async
(:class:`AsyncRedres`).

Requests are built and responses parsed by the generated endpoint modules
(``redres_client.api...``), so paths, verbs, headers and response models follow the committed
OpenAPI spec. Request documents (robot, task, settings, carriage) may be given as dicts, as paths
of JSON files, or as generated models; they are sent as the JSON they are, so the service — which
rejects unknown fields and names the offending field — stays the one judge of validity (the
generated models' ``from_dict`` would silently drop a misspelt key). Every non-2xx answer raises
:class:`~redres_lab.errors.RedresError` built from its problem+json body.
"""

from __future__ import annotations

import asyncio
import json
import os
import ssl
import time
import uuid
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import httpx

from redres_client import AuthenticatedClient
from redres_client.api.agent import list_executions as _list_executions
from redres_client.api.approval import approve_job as _approve_job
from redres_client.api.jobs import cancel_job as _cancel_job
from redres_client.api.jobs import get_job as _get_job
from redres_client.api.jobs import get_plan as _get_plan
from redres_client.api.jobs import list_jobs as _list_jobs
from redres_client.api.jobs import submit_job as _submit_job
from redres_client.api.plans import default_robot as _default_robot
from redres_client.api.plans import evaluate as _evaluate
from redres_client.api.plans import identify as _identify
from redres_client.api.studies import cancel_study as _cancel_study
from redres_client.api.studies import get_study as _get_study
from redres_client.api.studies import study_results as _study_results
from redres_client.api.studies import submit_study as _submit_study
from redres_client.models import Approval, Job, JobList, RobotSpec, StudyResultsFormat

from .arrays import PlanArrays
from .errors import JobCancelled, JobFailed, RedresError, WaitTimeout
from .executions import ExecutionArrays
from .progress import job_label, make_bar

Doc = Mapping[str, Any] | str | os.PathLike | Any

TERMINAL = ("succeeded", "failed", "cancelled")
STRATEGIES = ("non_redundant", "direct_global", "local", "two_stage")


def load_doc(doc: Doc, what: str = "document") -> dict[str, Any]:
    """A request document as a JSON dict: a mapping, a path of a JSON file, or a generated model."""
    if doc is None:
        raise ValueError(f"{what} is required")
    if isinstance(doc, (str, os.PathLike)):
        with open(doc, encoding="utf-8") as f:
            return json.load(f)
    if hasattr(doc, "to_dict"):
        return doc.to_dict()
    if isinstance(doc, Mapping):
        return json.loads(json.dumps(doc))  # a plain, detached copy (and proof it is JSON)
    raise TypeError(f"{what}: expected a mapping, a JSON file path or a redres_client model, got {type(doc)!r}")


def repo_root(start: str | os.PathLike | None = None) -> Path | None:
    """The redres repository containing ``start`` (default: this file), if any."""
    p = Path(start or __file__).resolve()
    for d in [p, *p.parents]:
        if (d / "model" / "data" / "task.default.json").is_file():
            return d
    return None


def default_task_path(start: str | os.PathLike | None = None) -> Path:
    """``model/data/task.default.json`` of the repository: ``$REDRES_REPO``, else the checkout that
    contains ``start`` (e.g. a script's ``__file__``), the working directory, or this package."""
    if os.environ.get("REDRES_REPO"):
        return Path(os.environ["REDRES_REPO"]) / "model" / "data" / "task.default.json"
    for where in (start, Path.cwd(), __file__):
        root = repo_root(where) if where is not None else None
        if root is not None:
            return root / "model" / "data" / "task.default.json"
    raise FileNotFoundError("cannot find the redres repository (model/data/task.default.json): set REDRES_REPO")


class _Body:
    """Adapter: the generated request builders call ``body.to_dict()``; this hands them the JSON."""

    def __init__(self, d: dict[str, Any]):
        self._d = d

    def to_dict(self) -> dict[str, Any]:
        return self._d


def _submit_body(task: Doc, strategy: str, settings: Doc | None, robot: Doc | None) -> dict[str, Any]:
    strategy = getattr(strategy, "value", strategy)
    body: dict[str, Any] = {"task": load_doc(task, "task"), "strategy": strategy}
    if settings is not None:
        body["settings"] = load_doc(settings, "settings")
    if robot is not None:
        body["robot"] = load_doc(robot, "robot")
    return body


def _evaluate_body(task: Doc, carriage: Doc, settings: Doc | None, robot: Doc | None) -> dict[str, Any]:
    body: dict[str, Any] = {"task": load_doc(task, "task"), "carriage": load_doc(carriage, "carriage")}
    if settings is not None:
        body["settings"] = load_doc(settings, "settings")
    if robot is not None:
        body["robot"] = load_doc(robot, "robot")
    return body


def _record_json(r: Any) -> dict[str, Any]:
    """An execution record as ``POST /v1/identify`` takes it: its ``id`` and ``samples``."""
    raw = getattr(r, "raw", None) or r
    return {"id": raw.get("id"), "samples": raw["samples"]}


def _check(resp: httpx.Response) -> httpx.Response:
    if resp.status_code >= 400:
        raise RedresError.from_problem(resp.status_code, resp.content)
    return resp


def _parse(module, client, resp: httpx.Response):
    """The generated model of a 2xx answer."""
    return module._parse_response(client=client, response=resp)


def _parse_optional(module, client, resp: httpx.Response):
    """The generated model, or ``None`` if the answer does not fit it (the arrays still work)."""
    try:
        return module._parse_response(client=client, response=resp)
    except (KeyError, TypeError, ValueError):
        return None


def _retry_after(resp: httpx.Response, default: float) -> float:
    try:
        return min(30.0, max(0.0, float(resp.headers.get("Retry-After", default))))
    except ValueError:
        return default


def _status_text(status: str, job: Any) -> str:
    """The bar's status text: the job status, and the service's estimate of the time left
    (``eta_s``) while it has one: ``"running, ~3 s left"``."""
    eta = getattr(job, "eta_s", None)
    if status == "running" and isinstance(eta, (int, float)) and eta >= 0:
        return f"{status}, ~{eta:.0f} s left"
    return status


def _job_outcome(job: Job, job_id: str, raise_on_failure: bool) -> Job:
    status = getattr(job.status, "value", job.status)
    if raise_on_failure and status == "failed":
        err = job.error if job.error else None
        code = getattr(err, "code", None) or "failed"
        field = getattr(err, "field", None)
        field = field if isinstance(field, str) else None
        raise JobFailed(job_id, code, field, getattr(err, "message", None), job=job)
    if raise_on_failure and status == "cancelled":
        err = job.error if job.error else None
        raise JobCancelled(job_id, getattr(err, "message", None), job=job)
    return job


def study_records(results: Mapping[str, Any]) -> list[dict[str, Any]]:
    """``GET /v1/studies/{id}/results`` as flat records: point, strategy, c1..c6, job_id, status,
    feasible, max_current_1..6 (A), peak_current (A), worst_cond_a, phi1..phi6, cost, pareto."""
    out = []
    for r in results["rows"]:
        rec: dict[str, Any] = {"point": r["point"], "strategy": r["strategy"]}
        rec.update({f"c{k}": r["weights"][f"c{k}"] for k in range(1, 7)})
        rec.update({k: r.get(k) for k in ("job_id", "status", "feasible")})
        rec.update({f"max_current_{k + 1}": v for k, v in enumerate(r.get("max_current") or [])})
        rec.update({k: r.get(k) for k in ("peak_current", "worst_cond_a")})
        rec.update({f"phi{k + 1}": v for k, v in enumerate(r.get("metrics") or [])})
        rec.update({"cost": r.get("cost"), "pareto": r["pareto"]})
        out.append(rec)
    return out


def study_frame(records: list[dict[str, Any]]):
    """Study records as a pandas DataFrame; a null ``cost`` or φ mean of a finished job is −inf
    (the JSON writes −∞ as null), other nulls NaN."""
    import pandas as pd

    df = pd.DataFrame.from_records(records)
    if df.empty:
        return df
    done = df["status"] == "succeeded" if "status" in df else True
    for c in ["cost", *[f"phi{k}" for k in range(1, 7)]]:
        if c in df:
            df[c] = pd.to_numeric(df[c], errors="coerce").astype(float)
            df.loc[done & df[c].isna(), c] = float("-inf")
    return df


class StudyView(dict):
    """A study as the service returns it (a plain dict), with a Jupyter card."""

    def _repr_html_(self) -> str:
        import html

        p = self.get("progress") or {}
        by = ", ".join(f"{k}: {v}" for k, v in (p.get("by_status") or {}).items())
        return (
            "<div class='redres-study'>"
            f"<b>study</b> {html.escape(str(self.get('name') or ''))} <code>{html.escape(str(self.get('id', '')))}</code>"
            f" · {html.escape(str(self.get('status', '')))}<br>"
            f"strategies: {html.escape(', '.join(self.get('strategies') or []))} · "
            f"jobs done {p.get('done', '?')} of {p.get('total', '?')} ({html.escape(by)})"
            "</div>"
        )


class _Base:
    def __init__(
        self,
        base_url: str,
        token: str,
        *,
        timeout: float = 60.0,
        retries: int = 5,
        poll_interval: tuple[float, float] = (0.05, 1.0),
        verify: bool | str | ssl.SSLContext = True,
    ) -> None:
        """``verify`` is httpx's: ``True`` checks the server against the system CA bundle, a
        path names a CA bundle (PEM) to trust instead, e.g. the lab CA, an ``ssl.SSLContext``
        is used as is. ``False`` disables the check: never against a service that can move
        a rig, since the bearer token goes to whoever answers."""
        self.base_url = base_url.rstrip("/")
        if isinstance(verify, (str, os.PathLike)):
            verify = ssl.create_default_context(cafile=os.fspath(verify))
        self.client = AuthenticatedClient(
            base_url=self.base_url,
            token=token,
            timeout=httpx.Timeout(timeout),
            raise_on_unexpected_status=False,
            verify_ssl=verify,
        )
        self.retries = retries
        self.poll_min, self.poll_max = poll_interval
        # job id → strategy of the jobs this client submitted: progress labels tell them apart
        self._strategy_of: dict[str, str] = {}

    def _label(self, job_id: str, label: str | None) -> str:
        return label or job_label(job_id, self._strategy_of.get(str(job_id)))


class Redres(_Base):
    """Synchronous helper.

    >>> r = Redres("http://127.0.0.1:8080", token="...")
    >>> job_id = r.submit("model/data/task.default.json", "two_stage")
    >>> r.wait(job_id)                 # progress bar on stderr; raises JobFailed / JobCancelled
    >>> p = r.plan(job_id)             # PlanArrays: p.t, p.current, p.summary["max_current"], ...
    """

    def close(self) -> None:
        self.client.get_httpx_client().close()

    def __enter__(self) -> Redres:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # -- transport ------------------------------------------------------------------------------
    def _send(self, kwargs: dict[str, Any], *, retry_429: bool) -> httpx.Response:
        http = self.client.get_httpx_client()
        for attempt in range(self.retries + 1):
            resp = http.request(**kwargs)
            if resp.status_code in (429, 503) and retry_429 and attempt < self.retries:
                time.sleep(_retry_after(resp, 0.5 * 2**attempt))
                continue
            return _check(resp)
        raise AssertionError("unreachable")

    # -- calls ----------------------------------------------------------------------------------
    def submit(
        self,
        task: Doc,
        strategy: str,
        settings: Doc | None = None,
        robot: Doc | None = None,
        *,
        idempotency_key: str | None = None,
    ) -> str:
        """Submit a planning job; returns its id. Retries a full queue (429) honouring Retry-After,
        under one idempotency key so a retry never creates a second job."""
        body = _Body(_submit_body(task, strategy, settings, robot))
        key = idempotency_key or str(uuid.uuid4())
        resp = self._send(_submit_job._get_kwargs(body=body, idempotency_key=key), retry_429=True)
        job_id = str(resp.json()["id"])
        self._strategy_of[job_id] = str(getattr(strategy, "value", strategy))
        return job_id

    def job(self, job_id: str) -> Job:
        """The job (typed model ``redres_client.models.Job``)."""
        resp = self._send(_get_job._get_kwargs(str(job_id)), retry_429=True)
        return _parse(_get_job, self.client, resp)

    def jobs(self, limit: int = 50, status: str | None = None, cursor: str | None = None) -> JobList:
        from redres_client.models import JobStatus
        from redres_client.types import UNSET

        kw = _list_jobs._get_kwargs(
            limit=limit, cursor=cursor if cursor else UNSET, status=JobStatus(status) if status else UNSET
        )
        return _parse(_list_jobs, self.client, self._send(kw, retry_429=True))

    def wait(
        self,
        job_id: str,
        progress: bool = True,
        timeout: float | None = 600.0,
        *,
        raise_on_failure: bool = True,
        label: str | None = None,
    ) -> Job:
        """Poll the job (backoff from 50 ms to 1 s) until it is terminal; return it.

        Raises :class:`JobFailed` / :class:`JobCancelled` (unless ``raise_on_failure=False``) and
        :class:`WaitTimeout` after ``timeout`` seconds (``None``: wait for ever). The progress bar
        is labelled ``label``, else by strategy and the random tail of the id
        (``"two_stage 3f9c2a1b"``), so concurrent jobs are told apart.
        """
        bar = make_bar(progress, self._label(job_id, label))
        t0 = time.monotonic()
        delay = self.poll_min
        try:
            while True:
                job = self.job(job_id)
                status = getattr(job.status, "value", job.status)
                bar.update(float(job.progress or 0.0), _status_text(status, job))
                if status in TERMINAL:
                    return _job_outcome(job, str(job_id), raise_on_failure)
                if timeout is not None and time.monotonic() - t0 > timeout:
                    raise WaitTimeout(str(job_id), timeout, status)
                time.sleep(delay)
                delay = min(self.poll_max, delay * 1.5)
        finally:
            bar.close()

    def plan(self, job_id: str) -> PlanArrays:
        """The plan of a succeeded job as numpy arrays (409 ``conflict`` until it has succeeded)."""
        resp = self._send(_get_plan._get_kwargs(str(job_id)), retry_429=True)
        return PlanArrays.from_json(resp.json(), model=_parse_optional(_get_plan, self.client, resp))

    def run(
        self,
        task: Doc,
        strategy: str,
        settings: Doc | None = None,
        robot: Doc | None = None,
        *,
        progress: bool = True,
        timeout: float | None = 600.0,
    ) -> PlanArrays:
        """submit + wait + plan."""
        job_id = self.submit(task, strategy, settings, robot)
        self.wait(job_id, progress=progress, timeout=timeout)
        return self.plan(job_id)

    def evaluate(
        self, task: Doc, carriage: Doc, settings: Doc | None = None, robot: Doc | None = None
    ) -> PlanArrays:
        """The plan implied by a given carriage trajectory, computed at once."""
        body = _Body(_evaluate_body(task, carriage, settings, robot))
        resp = self._send(_evaluate._get_kwargs(body=body), retry_429=True)
        return PlanArrays.from_json(resp.json(), model=_parse_optional(_evaluate, self.client, resp))

    def cancel(self, job_id: str) -> Job:
        """Cancel the job (a finished job is returned as it is)."""
        resp = self._send(_cancel_job._get_kwargs(str(job_id)), retry_429=False)
        return _parse(_cancel_job, self.client, resp)

    def approve(self, job_id: str, rig: str) -> Approval:
        """Approve a succeeded, feasible plan for ``rig`` (needs an approver token). An approval
        allows one run; once that run has its final execution record, ``approve`` again allows
        another (the job's ``execution`` shows the run the approval was spent on)."""
        kw = _approve_job._get_kwargs(str(job_id), body=_Body({"rig": rig}))
        resp = self._send(kw, retry_429=False)
        return _parse(_approve_job, self.client, resp)

    def executions(self, job_id: str) -> list[ExecutionArrays]:
        """The job's execution records, oldest first, as numpy arrays; compare one with its plan
        by ``r.executions(job_id)[-1].tracking(r.plan(job_id))``."""
        resp = self._send(_list_executions._get_kwargs(str(job_id)), retry_429=True)
        return [ExecutionArrays.from_json(e) for e in resp.json()["items"]]

    def identify(
        self,
        records: list[Any],
        robot: Doc | None = None,
        check: list[Any] | None = None,
        inertial: bool = False,
        window: float | None = None,
    ) -> dict[str, Any]:
        """Fit the robot's friction (and with ``inertial`` its identifiable inertial base
        parameters) to execution records (``ExecutionArrays`` from :meth:`executions`, or their
        JSON), checking the prediction on the ``check`` records the fit does not see
        (``POST /v1/identify``, MODEL.md §11). The answer's ``robot`` is the calibrated robot
        document; ``estimates`` each fitted value with its standard error; ``records`` the
        current residual per input before and after."""
        body: dict[str, Any] = {
            "records": [_record_json(r) for r in records],
            "inertial": bool(inertial),
        }
        if check:
            body["check"] = [_record_json(r) for r in check]
        if robot is not None:
            body["robot"] = load_doc(robot, "robot")
        if window is not None:
            body["window"] = float(window)
        resp = self._send(_identify._get_kwargs(body=_Body(body)), retry_429=True)
        return resp.json()

    # -- weight studies (JSON dicts: the shapes of clients/api/src/studies.rs) --------------------
    def submit_study(
        self,
        task: Doc,
        strategies: list[str],
        design: Mapping[str, Any],
        settings: Doc | None = None,
        robot: Doc | None = None,
        *,
        name: str | None = None,
        idempotency_key: str | None = None,
    ) -> str:
        """Create a weight study; returns its id. ``design`` is ``{"grid": {"c1": [...], ...}}`` or
        ``{"latin_hypercube": {"points": N, "seed": S, "ranges": {"c1": [lo, hi], ...}}}``.
        Retries 429 under one idempotency key, so a retry never creates a second study."""
        body: dict[str, Any] = {
            "task": load_doc(task, "task"),
            "strategies": [getattr(x, "value", x) for x in strategies],
            "design": dict(design),
        }
        if settings is not None:
            body["settings"] = load_doc(settings, "settings")
        if robot is not None:
            body["robot"] = load_doc(robot, "robot")
        if name is not None:
            body["name"] = name
        key = idempotency_key or str(uuid.uuid4())
        kw = _submit_study._get_kwargs(body=_Body(body), idempotency_key=key)
        return str(self._send(kw, retry_429=True).json()["id"])

    def study(self, study_id: str) -> StudyView:
        """The study with its progress (``progress.done`` / ``progress.total``, ``by_status``): a
        dict, shown as a card in Jupyter."""
        return StudyView(self._send(_get_study._get_kwargs(str(study_id)), retry_429=True).json())

    def wait_study(self, study_id: str, progress: bool = True, timeout: float | None = 3600.0) -> StudyView:
        """Poll until the study is no longer ``running``; return it. :class:`WaitTimeout` after
        ``timeout`` seconds."""
        bar = make_bar(progress, job_label(study_id, "study"))
        t0 = time.monotonic()
        delay = self.poll_min
        try:
            while True:
                st = self.study(study_id)
                p = st["progress"]
                bar.update(p["done"] / p["total"] if p["total"] else 1.0, st["status"])
                if st["status"] != "running":
                    return st
                if timeout is not None and time.monotonic() - t0 > timeout:
                    raise WaitTimeout(str(study_id), timeout, st["status"])
                time.sleep(delay)
                delay = min(self.poll_max, delay * 1.5)
        finally:
            bar.close()

    def study_results(self, study_id: str) -> dict[str, Any]:
        """``{study, rows, pareto}``: one row per child job, ``pareto`` = indices of the front."""
        return self._send(_study_results._get_kwargs(str(study_id)), retry_429=True).json()

    def study_rows(self, study_id: str) -> list[dict[str, Any]]:
        """The results as flat records, one dict per child job (see :func:`study_records`)."""
        return study_records(self.study_results(study_id))

    def study_table(self, study_id: str):
        """The results as a pandas DataFrame, one row per child job (columns: point, strategy,
        c1..c6, job_id, status, feasible, max_current_1..6 [A], peak_current [A], worst_cond_a,
        phi1..phi6, cost, pareto); a null cost (−∞, infeasible) is −inf."""
        return study_frame(self.study_rows(study_id))

    def study_csv(self, study_id: str) -> str:
        """The results as the service's CSV (header line first)."""
        kw = _study_results._get_kwargs(str(study_id), format_=StudyResultsFormat.CSV)
        return self._send(kw, retry_429=True).text

    def cancel_study(self, study_id: str) -> dict[str, Any]:
        """Cancel a study (its queued children); returns the study."""
        return self._send(_cancel_study._get_kwargs(str(study_id)), retry_429=True).json()

    def default_robot(self) -> RobotSpec:
        """The service's default robot (typed; ``.to_dict()`` for the JSON)."""
        resp = self._send(_default_robot._get_kwargs(), retry_429=True)
        return _parse(_default_robot, self.client, resp)

    def ready(self) -> bool:
        try:
            return self.client.get_httpx_client().get("/readyz").status_code == 200
        except httpx.HTTPError:
            return False


class AsyncRedres(_Base):
    """Asynchronous helper: the same calls as :class:`Redres`, as coroutines.

    >>> async with AsyncRedres(url, token) as r:
    ...     ids = [await r.submit(task, s) for s in ("direct_global", "two_stage")]
    ...     plans = await asyncio.gather(*(r.run_id(i) for i in ids))
    """

    async def aclose(self) -> None:
        await self.client.get_async_httpx_client().aclose()

    async def __aenter__(self) -> AsyncRedres:
        return self

    async def __aexit__(self, *exc) -> None:
        await self.aclose()

    async def _send(self, kwargs: dict[str, Any], *, retry_429: bool) -> httpx.Response:
        http = self.client.get_async_httpx_client()
        for attempt in range(self.retries + 1):
            resp = await http.request(**kwargs)
            if resp.status_code in (429, 503) and retry_429 and attempt < self.retries:
                await asyncio.sleep(_retry_after(resp, 0.5 * 2**attempt))
                continue
            return _check(resp)
        raise AssertionError("unreachable")

    async def submit(
        self,
        task: Doc,
        strategy: str,
        settings: Doc | None = None,
        robot: Doc | None = None,
        *,
        idempotency_key: str | None = None,
    ) -> str:
        body = _Body(_submit_body(task, strategy, settings, robot))
        key = idempotency_key or str(uuid.uuid4())
        resp = await self._send(_submit_job._get_kwargs(body=body, idempotency_key=key), retry_429=True)
        job_id = str(resp.json()["id"])
        self._strategy_of[job_id] = str(getattr(strategy, "value", strategy))
        return job_id

    async def job(self, job_id: str) -> Job:
        resp = await self._send(_get_job._get_kwargs(str(job_id)), retry_429=True)
        return _parse(_get_job, self.client, resp)

    async def wait(
        self,
        job_id: str,
        progress: bool = True,
        timeout: float | None = 600.0,
        *,
        raise_on_failure: bool = True,
        label: str | None = None,
    ) -> Job:
        bar = make_bar(progress, self._label(job_id, label))
        t0 = time.monotonic()
        delay = self.poll_min
        try:
            while True:
                job = await self.job(job_id)
                status = getattr(job.status, "value", job.status)
                bar.update(float(job.progress or 0.0), _status_text(status, job))
                if status in TERMINAL:
                    return _job_outcome(job, str(job_id), raise_on_failure)
                if timeout is not None and time.monotonic() - t0 > timeout:
                    raise WaitTimeout(str(job_id), timeout, status)
                await asyncio.sleep(delay)
                delay = min(self.poll_max, delay * 1.5)
        finally:
            bar.close()

    async def plan(self, job_id: str) -> PlanArrays:
        resp = await self._send(_get_plan._get_kwargs(str(job_id)), retry_429=True)
        return PlanArrays.from_json(resp.json(), model=_parse_optional(_get_plan, self.client, resp))

    async def run_id(self, job_id: str, *, progress: bool = False, timeout: float | None = 600.0) -> PlanArrays:
        """wait + plan of an already submitted job."""
        await self.wait(job_id, progress=progress, timeout=timeout)
        return await self.plan(job_id)

    async def run(
        self,
        task: Doc,
        strategy: str,
        settings: Doc | None = None,
        robot: Doc | None = None,
        *,
        progress: bool = False,
        timeout: float | None = 600.0,
    ) -> PlanArrays:
        job_id = await self.submit(task, strategy, settings, robot)
        return await self.run_id(job_id, progress=progress, timeout=timeout)

    async def evaluate(
        self, task: Doc, carriage: Doc, settings: Doc | None = None, robot: Doc | None = None
    ) -> PlanArrays:
        body = _Body(_evaluate_body(task, carriage, settings, robot))
        resp = await self._send(_evaluate._get_kwargs(body=body), retry_429=True)
        return PlanArrays.from_json(resp.json(), model=_parse_optional(_evaluate, self.client, resp))

    async def cancel(self, job_id: str) -> Job:
        resp = await self._send(_cancel_job._get_kwargs(str(job_id)), retry_429=False)
        return _parse(_cancel_job, self.client, resp)

    async def approve(self, job_id: str, rig: str) -> Approval:
        kw = _approve_job._get_kwargs(str(job_id), body=_Body({"rig": rig}))
        return _parse(_approve_job, self.client, await self._send(kw, retry_429=False))

    async def executions(self, job_id: str) -> list[ExecutionArrays]:
        resp = await self._send(_list_executions._get_kwargs(str(job_id)), retry_429=True)
        return [ExecutionArrays.from_json(e) for e in resp.json()["items"]]

    async def default_robot(self) -> RobotSpec:
        resp = await self._send(_default_robot._get_kwargs(), retry_429=True)
        return _parse(_default_robot, self.client, resp)
