"""Physics sanity: terrain changes speed and turning for the same PWM; zero PWM stops."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from conftest import ConstantPwm
from vinet_lightning.sim.drivers import PurePursuitDriver, reference_path
from vinet_lightning.sim.simulator import rollout
from vinet_lightning.terrains import default_catalog

KNOWN_TERRAINS = default_catalog().known  # the controlled terrains, p0..pk


def _steady(terrain, left, right, seconds=3.0):
    ro = rollout(terrain, ConstantPwm(left, right), seconds)
    return ro.twist[-20:].mean(axis=0)  # mean over the last second


def test_same_pwm_gives_different_speed_and_turn_rate_per_terrain():
    straight = {t: _steady(t, 0.6, 0.6)[0] for t in KNOWN_TERRAINS}
    turning = {t: _steady(t, 0.3, 0.7)[1] for t in KNOWN_TERRAINS}
    assert all(v > 0.1 for v in straight.values())
    assert all(w > 0.05 for w in turning.values())
    # the known terrains differ substantially: at least 10 % in speed or turn rate, pairwise
    for a, b in itertools.combinations(KNOWN_TERRAINS, 2):
        dv = abs(straight[a] - straight[b]) / max(straight[a], straight[b])
        dw = abs(turning[a] - turning[b]) / max(turning[a], turning[b])
        assert max(dv, dw) > 0.10, (a, b, dv, dw)
    # soft, resistive ground is slower than hard ground
    assert straight["mulch"] < 0.85 * straight["concrete"]
    assert straight["soil"] < straight["black_carpet"]


def test_terrain_effect_is_not_a_single_scale_factor():
    """The ratio of speeds between two terrains depends on the duty (deadband, load, slip)."""
    ratios = [_steady("mulch", d, d)[0] / _steady("concrete", d, d)[0] for d in (0.35, 0.6, 1.0)]
    assert max(ratios) - min(ratios) > 0.1


def test_zero_pwm_stops_the_robot():
    ro = rollout("concrete", ConstantPwm(0.8, 0.6, until=2.0), 4.0)
    moving = ro.t < 2.0
    assert np.abs(ro.twist[moving][-1]).max() > 0.1
    late = ro.t > 3.0
    assert np.abs(ro.twist[late]).max() < 1e-3
    assert np.ptp(ro.pose[late, 0]) < 1e-3 and np.ptp(ro.pose[late, 1]) < 1e-3


def test_zero_pwm_from_rest_never_moves():
    ro = rollout("grass", ConstantPwm(0.0, 0.0), 2.0, start_pose=(1.0, 2.0, 0.5))
    assert np.allclose(ro.pose, [1.0, 2.0, 0.5])


@pytest.mark.parametrize("terrain", ["concrete", "mulch"])
def test_duty_inside_deadband_does_not_move(terrain):
    ro = rollout(terrain, ConstantPwm(0.05, 0.05), 1.0)
    assert np.abs(ro.twist).max() < 1e-6


def test_spin_in_place_turns_without_translating():
    ro = rollout("smooth_tiles", ConstantPwm(-0.6, 0.6), 3.0)
    assert abs(ro.twist[-1, 0]) < 0.01 and ro.twist[-1, 1] > 0.5
    assert np.hypot(*ro.pose[-1, :2]) < 0.05


def test_pure_pursuit_tracks_and_terrain_changes_tracking():
    path = reference_path("circle", start=(0.0, 0.0, 0.0), size=1.5)
    err = {}
    for terrain in ("concrete", "mulch"):
        from vinet_lightning.sim.robot import load_robot

        ro = rollout(terrain, PurePursuitDriver(load_robot(), path, speed=0.4), 20.0)
        d = np.hypot(path[None, :, 0] - ro.pose[:, :1], path[None, :, 1] - ro.pose[:, 1:2]).min(1)
        err[terrain] = float(np.sqrt(np.mean(d**2)))
        assert not np.isnan(ro.cmd).any()
    assert max(err.values()) < 0.3
    assert err["concrete"] != pytest.approx(err["mulch"], rel=0.05)


def test_rollout_is_deterministic():
    from vinet_lightning.sim.drivers import WanderDriver
    from vinet_lightning.sim.robot import load_robot
    from vinet_lightning.sim.world import load_world

    w = load_world("transition")
    a = rollout(w, WanderDriver(load_robot(), w.bounds, seed=5), 5.0, seed=2)
    b = rollout(w, WanderDriver(load_robot(), w.bounds, seed=5), 5.0, seed=2)
    np.testing.assert_array_equal(a.pose, b.pose)
    np.testing.assert_array_equal(a.terrain, b.terrain)


def test_wander_stays_inside_the_world():
    from vinet_lightning.sim.drivers import WanderDriver
    from vinet_lightning.sim.robot import load_robot
    from vinet_lightning.sim.world import load_world

    w = load_world("mulch_soil_artificial_grass")
    ro = rollout(w, WanderDriver(load_robot(), w.bounds, seed=1), 60.0)
    x0, x1, y0, y1 = w.bounds
    assert (ro.pose[:, 0] > x0 - 0.5).all() and (ro.pose[:, 0] < x1 + 0.5).all()
    assert (ro.pose[:, 1] > y0 - 0.5).all() and (ro.pose[:, 1] < y1 + 0.5).all()
    assert 0.15 < np.mean(ro.twist[:, 0]) < 0.6
