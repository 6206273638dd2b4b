"""The helper layer against a live `redres serve`: submit, wait, plan, cancel, approval with the
right and the wrong role, bad input as a typed exception with the field path, async use."""

from __future__ import annotations

import asyncio
import copy
import time

import numpy as np
import pytest

from redres_client.models import Approval, Job, JobStatus, RobotSpec
from redres_lab import AsyncRedres, JobCancelled, Redres, RedresError

FAST_DG = {"direct_global": {"max_evaluations": 40, "population": 8, "generations": 2}}


@pytest.fixture(scope="module")
def two_stage_job(server, task):
    """One succeeded two_stage job shared by the plan and approval tests."""
    with Redres(server["url"], server["tokens"]["planner"]) as r:
        job_id = r.submit(task, "two_stage")
        job = r.wait(job_id, progress=True, timeout=300)
        return job_id, job


def test_submit_wait_succeeds(two_stage_job):
    job_id, job = two_stage_job
    assert isinstance(job, Job)
    assert str(job.id) == job_id
    assert job.status == JobStatus.SUCCEEDED
    assert job.progress == pytest.approx(1.0)


def test_plan_arrays_have_the_right_shapes(planner, two_stage_job, task):
    job_id, _ = two_stage_job
    p = planner.plan(job_id)
    n = round(1.3 / task["sample_period"]) + 1
    assert p.strategy == "two_stage"
    assert p.t.shape == (n,)
    assert p.t[0] == 0.0 and p.t[-1] == pytest.approx(1.3)
    for name in ("pose", "theta", "theta_dot", "zeta", "zeta_dot", "zeta_ddot", "beta"):
        assert getattr(p, name).shape == (n, 3), name
    for name in ("torque", "current", "current_rotor"):
        assert getattr(p, name).shape == (n, 6), name
        assert getattr(p, name).dtype == np.float64
    assert p.reference_zeta is not None and p.reference_zeta.shape == (n, 3)
    assert set(p.metrics) >= {"phi1", "phi2", "phi3", "phi4", "phi5"}
    assert all(v.shape == (n,) for v in p.metrics.values())
    assert p.max_current.shape == (6,)
    # summary.max_current is the largest |mechanism + rotor| current per input
    np.testing.assert_allclose(p.max_current, np.abs(p.current_total).max(axis=0), rtol=1e-9, atol=1e-12)
    assert np.isfinite(p.max_cond_a) and p.max_cond_a >= 1.0
    assert p.model is not None  # the generated typed model parsed too
    assert len(p.model.t) == n


def test_plan_before_success_is_a_conflict(planner, task):
    # long by its budget (see test_cancel_a_long_job), so the plan is asked for before it exists
    long = {"max_evaluations": 10_000_000, "generations": 1_000_000, "population": 200}
    job_id = planner.submit(task, "direct_global", settings={"direct_global": long})
    try:
        with pytest.raises(RedresError) as e:
            planner.plan(job_id)
        assert e.value.status == 409
        assert e.value.code == "conflict"
    finally:
        planner.cancel(job_id)


def test_cancel_a_long_job(planner, task):
    # long by its budget, not by the machine's speed: 6 M coarse evaluations in the global phase
    # (a solve of a few seconds at most could end before the cancel arrives)
    long = {"max_evaluations": 10_000_000, "generations": 1_000_000, "population": 200}
    job_id = planner.submit(task, "direct_global", settings={"direct_global": long})
    deadline = time.monotonic() + 60
    while planner.job(job_id).status == JobStatus.QUEUED and time.monotonic() < deadline:
        time.sleep(0.1)
    job = planner.cancel(job_id)
    assert isinstance(job, Job)
    with pytest.raises(JobCancelled) as e:
        planner.wait(job_id, progress=False, timeout=60)
    assert e.value.code == "cancelled"
    final = planner.wait(job_id, progress=False, timeout=5, raise_on_failure=False)
    assert final.status == JobStatus.CANCELLED
    assert final.finished_at is not None


def test_approval_right_role(approver, two_stage_job):
    job_id, job = two_stage_job
    assert job.feasible is True
    a = approver.approve(job_id, "rig-1")
    assert isinstance(a, Approval)
    assert a.rig == "rig-1"
    assert len(a.plan_sha256) == 64
    again = approver.job(job_id)
    assert again.approval is not None and again.approval.plan_sha256 == a.plan_sha256


def test_approval_wrong_role_is_forbidden(planner, two_stage_job):
    job_id, _ = two_stage_job
    with pytest.raises(RedresError) as e:
        planner.approve(job_id, "rig-1")
    assert e.value.status == 403
    assert e.value.code == "forbidden"
    assert e.value.field is None


def test_validation_error_names_the_field(planner, task, robot_json):
    bad = copy.deepcopy(robot_json)
    bad["chains"][1]["l2"] = -1
    with pytest.raises(RedresError) as e:
        planner.submit(task, "two_stage", robot=bad)
    err = e.value
    assert err.status == 422
    assert err.code == "invalid_field"
    assert err.field == "robot.chains[1].l2"
    assert "robot.chains[1].l2" in str(err)


def test_unknown_settings_field_is_not_dropped(planner, task):
    """A misspelt weight reaches the service (which refuses it), not a silent default."""
    with pytest.raises(RedresError) as e:
        planner.submit(task, "two_stage", settings={"weights": {"c7": 1.0}})
    assert e.value.code == "invalid_field"
    assert e.value.field == "settings.weights.c7"


def test_unknown_token(server, task):
    with Redres(server["url"], "not-a-token") as r:
        with pytest.raises(RedresError) as e:
            r.submit(task, "two_stage")
    assert e.value.status == 401 and e.value.code == "unauthorized"


def test_reader_cannot_submit(server, task):
    with Redres(server["url"], server["tokens"]["reader"]) as r:
        with pytest.raises(RedresError) as e:
            r.submit(task, "two_stage")
    assert e.value.status == 403 and e.value.code == "forbidden"


def test_default_robot_and_evaluate(planner, task):
    robot = planner.default_robot()
    assert isinstance(robot, RobotSpec)
    assert len(robot.chains) == 3
    assert robot.chains[0].prismatic_actuator.current_peak > 0
    p = planner.evaluate(task, {"quintic": {"initial": [0.0, 0.0, 0.0], "final": [0.0, 0.0, 0.0]}})
    assert p.strategy == "evaluation"
    assert p.current.shape == (p.n_samples, 6)
    np.testing.assert_allclose(p.zeta, 0.0, atol=1e-12)


def test_async_client(server, task):
    async def go():
        async with AsyncRedres(server["url"], server["tokens"]["planner"]) as r:
            ids = [await r.submit(task, "direct_global", settings=FAST_DG) for _ in range(2)]
            plans = await asyncio.gather(*(r.run_id(i, timeout=300) for i in ids))
            robot = await r.default_robot()
            return plans, robot

    plans, robot = asyncio.run(go())
    assert [p.strategy for p in plans] == ["direct_global", "direct_global"]
    # same seed, same settings: the solver is deterministic
    np.testing.assert_array_equal(plans[0].zeta, plans[1].zeta)
    assert len(robot.chains) == 3


def test_auto_names_the_winner_and_least_violation_margins_are_data(planner, task):
    """strategy "auto" returns the best plan of the four and says which won (MODEL.md §6, §9);
    an infeasible plan carries each violation's margin as data (`excess`, in the limit's units)."""
    job_id = planner.submit(task, "auto")
    planner.wait(job_id, progress=False, timeout=300)
    p = planner.plan(job_id)
    assert p.strategy == "direct_global"  # the default task's best plan
    cands = p.model.solver.candidates
    assert [c.strategy for c in cands] == ["non_redundant", "direct_global", "local", "two_stage"]
    assert [c.chosen for c in cands] == [False, True, False, False]
    assert cands[1].feasible and cands[1].cost == pytest.approx(p.model.cost, rel=1e-12)
    assert not cands[0].feasible and cands[0].violation > 0
    # the held carriages cross a singularity and overload the drives on the default task
    nr = planner.submit(task, "non_redundant")
    planner.wait(nr, progress=False, timeout=120)
    q = planner.plan(nr).model
    assert not q.feasible
    currents = [v for v in q.violations if v.kind.value in ("current_peak", "current_continuous")]
    assert currents, [v.kind for v in q.violations]
    for v in currents:
        assert v.excess == pytest.approx(v.value - v.limit, rel=1e-12)
        assert v.input_ in (1, 2, 3)
