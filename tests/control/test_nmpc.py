"""NMPC of eq. (4): regression against saved closed-loop trajectories, solvers, save/load, order."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest

from vinet_lightning.control.nmpc import NMPC, NMPCSettings
from vinet_lightning.control.reference import ReferenceSpec, make_reference
from vinet_lightning.control.tracking import tracking_error
from vinet_lightning.control.unicycle import euler_step

DATA = Path(__file__).parent / "data"
CASES = {
    "straight": ReferenceSpec("straight", speed=0.3, length=2.0),
    "circle": ReferenceSpec("circle", speed=0.3, radius=0.8, loops=0.5),
}
START = np.array([0.0, 0.08, 0.1])  # off the reference: the controller must converge


def closed_loop(spec: ReferenceSpec, settings: NMPCSettings) -> dict:
    """Track the reference on the exact unicycle model from START; the do-mpc-style test case."""
    ref = make_reference(spec)
    mpc = NMPC(settings).setup()
    ts, n = settings.ts, settings.horizon
    x, xs, us = START.copy(), [START.copy()], []
    for k in range(round(ref.duration / ts) + 10):
        tt = (k + 1 + np.arange(n)) * ts
        res = mpc.step(x, ref.states(tt), ref.inputs(tt))
        x = euler_step(x, res.u, ts)
        xs.append(x)
        us.append(res.u)
    t = np.arange(len(xs)) * ts
    return {"t": t, "x": np.array(xs), "u": np.array(us), "ref": ref, "faults": mpc.faults}


@pytest.mark.parametrize("case", sorted(CASES))
def test_converges_and_matches_saved_reference(case):
    # budget far above any solve: a loaded CI machine must not turn a late solve into a fault
    run = closed_loop(CASES[case], NMPCSettings(time_budget_s=1.0))
    ref = run["ref"]
    # converged: the second half is tracked to millimetres and the robot ends at the goal
    half = len(run["t"]) // 2
    late = tracking_error(run["t"][half:], run["x"][half:, :2], ref)
    assert late.overall < 0.01
    assert np.linalg.norm(run["x"][-1, :2] - ref.states([ref.duration])[0, :2]) < 0.01
    assert run["faults"].total() == 0
    path = DATA / f"nmpc_{case}.json"
    if os.environ.get("VINET_REGEN_REFERENCE") == "1":
        path.write_text(json.dumps({"x": run["x"].tolist(), "u": run["u"].tolist()}) + "\n")
    assert path.is_file(), f"{path} missing: run once with VINET_REGEN_REFERENCE=1"
    saved = json.loads(path.read_text())
    np.testing.assert_allclose(run["x"], np.array(saved["x"]), atol=1e-5)
    np.testing.assert_allclose(run["u"], np.array(saved["u"]), atol=1e-4)


def test_respects_input_and_rate_bounds():
    s = NMPCSettings(u_max=(0.25, 0.5), u_min=(-0.25, -0.5), du_max=(0.5, 2.0))
    mpc = NMPC(s).setup()
    x, u_last = np.zeros(3), np.zeros(2)
    far = np.tile([3.0, 2.0, 0.5], (s.horizon, 1))  # a target far away: bounds must bind
    for _ in range(30):
        res = mpc.step(x, far)
        assert np.all(res.u <= np.array(s.u_max) + 1e-6) and np.all(
            res.u >= np.array(s.u_min) - 1e-6
        )
        assert np.all(np.abs(res.u - u_last) <= np.array(s.du_max) * s.ts + 1e-6)
        u_last = res.u
        x = euler_step(x, res.u, s.ts)
    assert res.u[0] == pytest.approx(0.25, abs=1e-4)


def test_ipopt_and_sqpmethod_agree():
    ref = make_reference(CASES["circle"])
    n = 20
    tt = (1 + np.arange(n)) * 0.05
    args = (START, ref.states(tt), ref.inputs(tt))
    # a generous time budget: this compares solutions, and a loaded machine must not fail it
    a = NMPC(NMPCSettings(time_budget_s=5.0)).setup().step(*args)
    b = NMPC(NMPCSettings(solver="ipopt", max_iter=100, time_budget_s=5.0)).setup().step(*args)
    assert a.status == b.status == "ok"
    np.testing.assert_allclose(a.plan, b.plan, atol=1e-4)


def test_function_save_load_round_trip(tmp_path):
    # a generous time budget: on a loaded CPU a first solve over 25 ms is an over_budget fault
    # (zero input), which is not what this round trip checks
    s = NMPCSettings(horizon=10, time_budget_s=60.0)
    mpc = NMPC(s).setup()
    mpc.save(tmp_path / "nmpc.casadi")
    back = NMPC.load(tmp_path / "nmpc.casadi", s)
    ref = make_reference(CASES["straight"])
    tt = (1 + np.arange(10)) * s.ts
    np.testing.assert_allclose(
        mpc.step(START, ref.states(tt), ref.inputs(tt)).u,
        back.step(START, ref.states(tt), ref.inputs(tt)).u,
        atol=1e-12,
    )
    from vinet_lightning.errors import UserError

    with pytest.raises(UserError, match="horizon 20 need"):
        NMPC.load(tmp_path / "nmpc.casadi", NMPCSettings(horizon=20))


def test_step_before_setup_is_a_clear_error():
    mpc = NMPC(NMPCSettings(horizon=5))
    with pytest.raises(RuntimeError, match=r"step\(\) called before setup\(\)"):
        mpc.step(np.zeros(3), np.zeros((5, 3)))
    with pytest.raises(RuntimeError, match=r"save\(\) called before setup\(\)"):
        mpc.save("x.casadi")
    mpc.setup()
    with pytest.raises(ValueError, match=r"x_ref must be \(5, 3\)"):
        mpc.step(np.zeros(3), np.zeros((4, 3)))


def test_heading_wraps_to_the_reference():
    """A robot heading reported as θ − 2π must not spin around to catch up."""
    s = NMPCSettings(horizon=10)
    mpc = NMPC(s).setup()
    ref = np.tile([0.0, 0.0, 3.0], (10, 1))
    res = mpc.step(np.array([0.0, 0.0, 3.0 - 2 * np.pi]), ref)
    assert abs(res.u[1]) < 1e-3
