"""Helper-layer pieces that need no server: problem+json parsing, null handling, progress bar."""

from __future__ import annotations

import io
import pickle

import numpy as np

from redres_lab import JobFailed, PlanArrays, RedresError
from redres_lab.progress import _Plain


def test_problem_json_becomes_typed_error():
    body = (
        b'{"type":"/problems/invalid_field","title":"Bad Request","status":400,'
        b'"detail":"robot.chains[1].l2: must be > 0 (got -1)","code":"invalid_field","field":"robot.chains[1].l2"}'
    )
    e = RedresError.from_problem(400, body)
    assert (e.status, e.code, e.field) == (400, "invalid_field", "robot.chains[1].l2")
    assert e.title == "Bad Request" and e.type == "/problems/invalid_field"
    assert "must be > 0" in str(e)
    e2 = pickle.loads(pickle.dumps(e))
    assert (e2.status, e2.code, e2.field, e2.detail) == (e.status, e.code, e.field, e.detail)


def test_non_problem_bodies_still_raise_with_a_code():
    e = RedresError.from_problem(502, b"<html>bad gateway</html>")
    assert e.status == 502 and e.code == "http_502" and "bad gateway" in e.detail
    assert RedresError.from_problem(403, b"").code == "forbidden"


def test_job_failed_is_a_redres_error():
    e = JobFailed("j1", "invalid_field", "task.waypoints[1].t", "times must increase")
    assert isinstance(e, RedresError) and e.status is None and e.field == "task.waypoints[1].t"


def test_nulls_become_nan_or_minus_inf():
    d = {
        "strategy": "local",
        "feasible": False,
        "violations": [{"kind": "unreachable", "sample": 1}],
        "sample_period": 0.1,
        "t": [0.0, 0.1],
        "theta": [[0.0, 0.1, 0.2], [None, None, None]],
        "current": [[0.0] * 6, [None] * 6],
        "current_rotor": [[0.0] * 6, [0.0] * 6],
        "metrics": {"phi1": [-1.5, None]},
        "summary": {"phi1": None, "max_cond_a": None, "max_current": [1.0] * 6},
        "cost": None,
        "phi6": None,
        "solver": {"status": "stalled"},
    }
    p = PlanArrays.from_json(d)
    assert p.theta.shape == (2, 3) and np.isnan(p.theta[1]).all()
    assert p.current.shape == (2, 6) and p.n_inputs == 6
    assert p.cost == float("-inf") and np.isnan(p.phi6)
    assert p.summary["phi1"] == float("-inf") and np.isnan(p.max_cond_a)
    assert np.isnan(p.metrics["phi1"][1])
    assert p.zeta.shape == (0, 3)  # absent field: empty, right width


def test_plain_progress_bar_logs_steps():
    s = io.StringIO()
    bar = _Plain("job x", s)
    for f in (0.0, 0.01, 0.05, 0.12, 0.5, 1.0):
        bar.update(f, "running")
    bar.update(1.0, "succeeded")
    bar.close()
    lines = s.getvalue().splitlines()
    assert lines[0].startswith("job x   0% running")
    assert lines[-1].startswith("job x 100% succeeded")
    assert len(lines) == 5  # 0 %, 12 %, 50 %, 100 % running, 100 % succeeded
