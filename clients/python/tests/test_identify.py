"""Identification through redres_lab against a live `redres serve`: a "true" robot with friction
is evaluated on the excitation-like default task with moving carriages, its predicted currents
posted as execution records would carry them, and ``Redres.identify`` with the default robot
(no friction) recovers the friction; the calibrated robot's plan then overlays the record
(``plot.current_overlay``). The rig-sim loop is checked by clients/agent/tests/it/calibration.rs."""

from __future__ import annotations

import numpy as np
import pytest

from redres_lab import ExecutionArrays, Redres, plot

COULOMB = (0.3, 0.4)  # A: revolute, prismatic
VISCOUS = (0.05, 2.0)  # A/(rad/s), A/(m/s)


def _true_robot(r: Redres) -> dict:
    robot = r.default_robot().to_dict()
    for ch in robot["chains"]:
        for k, a in enumerate(("revolute_actuator", "prismatic_actuator")):
            ch[a]["coulomb"] = COULOMB[k]
            ch[a]["viscous"] = VISCOUS[k]
    return robot


def _record(plan, name: str) -> dict:
    """The plan's motion and total current as the samples of a stored execution record."""
    pos = np.hstack([plan.theta, plan.zeta])
    cur = plan.current_total
    return {
        "id": name,
        "samples": [
            {"input": j + 1, "t": plan.t.tolist(), "position": pos[:, j].tolist(), "current": cur[:, j].tolist()}
            for j in range(6)
        ],
    }


# The default task at the drives' 5 ms SYNC: identification needs ≥ 100 samples beyond its
# windows' edges (MODEL.md §11).
TASK = {
    "sample_period": 0.005,
    "waypoints": [{"t": 0.0, "pose": [0.08, 0.0, 0.0]}, {"t": 1.3, "pose": [0.08, -0.17, 0.1]}],
}


def test_identify_recovers_friction_and_the_overlay_shows_it(server):
    task = TASK
    with Redres(server["url"], server["tokens"]["planner"]) as r:
        truth = _true_robot(r)
        carriage = {"quintic": {"initial": [0.0, 0.0, 0.0], "final": [0.05, -0.05, 0.04]}}
        measured = r.evaluate(task, carriage, robot=truth)
        assert measured.current_friction.shape == measured.current.shape
        rec = _record(measured, "synthetic")
        id_ = r.identify([rec])
        for e in id_["estimates"]:
            prismatic = "prismatic" in e["name"]
            want = (COULOMB if e["name"].endswith("coulomb") else VISCOUS)[int(prismatic)]
            assert abs(e["estimate"] - want) <= 0.05 * want, e
        assert id_["records"][0]["fitted"] is True
        calibrated = id_["robot"]
        nominal_plan = r.evaluate(task, carriage)
        calibrated_plan = r.evaluate(task, carriage, robot=calibrated)
        # the calibrated plan predicts what was "measured"; the nominal one misses the friction
        err = lambda p: float(np.sqrt(np.nanmean((p.current_total - measured.current_total) ** 2)))
        assert err(calibrated_plan) < 0.1 * err(nominal_plan)
        # a record too short is refused with the field named
        short = {"id": "short", "samples": [dict(s, t=s["t"][:40], position=s["position"][:40], current=s["current"][:40]) for s in rec["samples"]]}
        with pytest.raises(Exception) as bad:
            r.identify([short])
        assert "records[0]" in str(bad.value) and "too short" in str(bad.value)
    fig = plot.current_overlay(
        ExecutionArrays.from_json(rec),
        {"nominal robot": nominal_plan, "calibrated robot": calibrated_plan},
    )
    assert len(fig.axes) == 6
