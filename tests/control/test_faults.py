"""Faults in the loop: late or failed solves, NaN inputs, infeasible references — never a crash."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from vinet_lightning.control.nmpc import NMPC, NMPCSettings
from vinet_lightning.control.reference import ReferenceSpec, make_reference
from vinet_lightning.errors import UserError

N = 10


def _ref(k: int, ref) -> tuple[np.ndarray, np.ndarray]:
    tt = (k + 1 + np.arange(N)) * 0.05
    return ref.states(tt), ref.inputs(tt)


@pytest.fixture(scope="module")
def ref():
    return make_reference(ReferenceSpec("straight", speed=0.3, length=3.0))


def _drive(mpc: NMPC, ref, steps: int, start: int = 0) -> list:
    x = np.zeros(3)
    out = []
    for k in range(start, start + steps):
        res = mpc.step(x, *_ref(k, ref))
        out.append(res)
        x = x + 0.05 * np.array([res.u[0] * np.cos(x[2]), res.u[0] * np.sin(x[2]), res.u[1]])
    return out


def test_over_budget_shifts_then_stops_safely(ref):
    s = NMPCSettings(horizon=N, max_shift_steps=3, time_budget_s=1.0)
    mpc = NMPC(s).setup()
    good = _drive(mpc, ref, 60)  # up to speed (generous budget: no fault from a loaded machine)
    assert all(r.status == "ok" for r in good)
    plan = good[-1].plan
    mpc.settings = NMPCSettings(horizon=N, max_shift_steps=3, time_budget_s=0.0)  # every solve late
    late = _drive(mpc, ref, 12, start=60)
    assert [r.status for r in late[:3]] == ["shifted"] * 3
    np.testing.assert_allclose([r.u for r in late[:3]], plan[1:4])  # the shifted previous plan
    assert all(r.status == "safe_stop" for r in late[3:])
    speeds = [r.u[0] for r in late[3:]]
    assert all(a >= b for a, b in itertools.pairwise(speeds)) and speeds[-1] == 0.0
    assert abs(speeds[0] - plan[3][0]) <= s.du_max[0] * s.ts + 1e-9  # braking within Δu bounds
    assert mpc.faults.over_budget == 12 and mpc.faults.shifted == 3 and mpc.faults.safe_stop == 9


def test_failed_solver_is_counted_and_bridged(ref):
    # one SQP iteration cannot converge from a cold start far from the optimum: a real failure
    mpc = NMPC(NMPCSettings(horizon=N, max_iter=1)).setup()
    far = np.tile([2.0, 1.5, 1.0], (N, 1))
    res = [mpc.step(np.zeros(3), far) for _ in range(3)]
    assert mpc.faults.solver_failed >= 1
    assert all(np.isfinite(r.u).all() for r in res)
    assert res[0].status == "safe_stop" and res[0].fault == "solver_failed"  # no plan yet


def test_nan_inputs_never_reach_the_solver(ref):
    mpc = NMPC(NMPCSettings(horizon=N)).setup()
    _drive(mpc, ref, 20)
    x_ref, u_ref = _ref(20, ref)
    res = mpc.step(np.array([np.nan, 0.0, 0.0]), x_ref, u_ref)
    assert res.status == "shifted" and res.fault == "nan_input"
    x_ref[3, 1] = np.inf
    assert mpc.step(np.zeros(3), x_ref, u_ref).fault == "nan_input"
    assert mpc.faults.nan_input == 2
    mpc.reset()
    assert mpc.faults.total() == 0


def test_infeasible_reference_is_rejected_with_the_time():
    s = NMPCSettings()
    fast = make_reference(ReferenceSpec("circle", speed=0.7, radius=1.0))
    with pytest.raises(
        UserError, match=r"needs v = 0\.700 at t = .* outside .*\[-0\.500, 0\.500\]"
    ):
        fast.check_feasible(np.array(s.u_min), np.array(s.u_max), np.array(s.du_max))
    tight = make_reference(ReferenceSpec("circle", speed=0.4, radius=0.2))
    with pytest.raises(UserError, match="needs ω"):
        tight.check_feasible(np.array(s.u_min), np.array(s.u_max), np.array(s.du_max))
    jerky = make_reference(ReferenceSpec("straight", speed=0.3, accel=5.0))
    with pytest.raises(UserError, match="faster than du_max"):
        jerky.check_feasible(np.array(s.u_min), np.array(s.u_max), np.array(s.du_max))
    broken = make_reference(ReferenceSpec("straight"))
    broken.x[5] = np.nan
    with pytest.raises(UserError, match=r"NaN/inf at t = 0\.05 s"):
        broken.check_feasible(np.array(s.u_min), np.array(s.u_max), np.array(s.du_max))
