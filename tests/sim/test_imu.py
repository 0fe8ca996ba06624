"""IMU sanity: gravity at rest, vibration energy grows with roughness and with speed."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from conftest import ConstantPwm
from vinet_lightning.sim.imu import make_profiles, simulate_imu
from vinet_lightning.sim.sensors import HISTORY_FIELDS
from vinet_lightning.sim.simulator import Simulator


def _imu(terrain: str, duty: float, seconds: float = 8.0, seed: int = 0):
    sim = Simulator(terrain, seed=seed, camera=False)
    ro = sim.run(ConstantPwm(duty, duty), seconds, keep_history=True)
    hist = {k: ro.history[:, i] for i, k in enumerate(HISTORY_FIELDS)}
    imu = simulate_imu(
        hist,
        sim.world,
        sim.robot,
        make_profiles(sim.world, sim.robot, sim.rngs["profile"]),
        sim.rngs["imu"],
    )
    return imu, ro


def _band_energy(x: np.ndarray, rate: float, lo: float, hi: float) -> float:
    """Mean power of x between lo and hi Hz (the 30 Hz resampled IMU keeps < 15 Hz)."""
    x = x - x.mean()
    f = np.fft.rfftfreq(len(x), 1.0 / rate)
    p = np.abs(np.fft.rfft(x)) ** 2
    return float(p[(f >= lo) & (f < hi)].sum() / len(x) ** 2)


def test_level_robot_at_rest_reads_gravity_on_z():
    imu, _ = _imu("concrete", 0.0, seconds=2.0)
    mean = imu.accel.mean(axis=0)
    assert mean[2] == pytest.approx(9.81, abs=0.05)
    assert abs(mean[0]) < 0.05 and abs(mean[1]) < 0.05
    assert np.abs(imu.gyro.mean(axis=0)).max() < 0.01
    assert len(imu.t) == 401  # 200 Hz over 2 s, both ends
    np.testing.assert_allclose(np.linalg.norm(imu.quat, axis=1), 1.0)


def test_forward_acceleration_shows_on_x_when_starting():
    imu, _ = _imu("concrete", 0.8, seconds=1.0)
    assert imu.accel[:40, 0].mean() > 0.5  # the first 0.2 s: speeding up


def test_vibration_grows_with_roughness():
    energy = {}
    for terrain in ("black_carpet", "concrete", "soil", "rocky_surface"):
        imu, _ = _imu(terrain, 0.7)
        a = imu.accel[200:]  # skip the start
        energy[terrain] = sum(_band_energy(a[:, k], 200.0, 0.5, 15.0) for k in range(3))
    assert energy["black_carpet"] < energy["concrete"] < energy["soil"] < energy["rocky_surface"]
    assert energy["rocky_surface"] > 10 * energy["black_carpet"]


@pytest.mark.parametrize("terrain", ["grass", "small_rocks"])
def test_vibration_grows_with_speed(terrain):
    slow, ro_slow = _imu(terrain, 0.4)
    fast, ro_fast = _imu(terrain, 0.95)
    assert ro_fast.twist[-1, 0] > 1.5 * ro_slow.twist[-1, 0]
    e_slow = _band_energy(slow.accel[200:, 2], 200.0, 0.5, 100.0)
    e_fast = _band_energy(fast.accel[200:, 2], 200.0, 0.5, 100.0)
    assert e_fast > 2 * e_slow


def test_terrains_differ_below_15_hz_at_driving_speed():
    """What survives the 30 Hz resampling must still tell smooth from rough ground."""
    e = {}
    for terrain in ("smooth_tiles", "mulch"):
        imu, _ = _imu(terrain, 0.6)
        e[terrain] = _band_energy(imu.gyro[200:, 1], 200.0, 0.5, 15.0)
    assert e["mulch"] > 5 * e["smooth_tiles"]


# Roughness classes of the catalogue, smoothest first; what a 30 Hz IMU keeps (< 12 Hz after the
# anti-aliasing filter of data/) must order them, with whole classes apart.
ROUGHNESS_CLASSES = [
    ["black_carpet", "green_carpet", "artificial_grass", "smooth_tiles"],
    ["concrete", "asphalt", "grass"],
    ["soil", "mulch"],
    ["rocky_surface", "wood_rocks", "small_rocks"],
]


def test_roughness_classes_separate_below_12_hz_when_wandering():
    from vinet_lightning.sim.drivers import WanderDriver

    energy = {}
    for terrain in (t for cls in ROUGHNESS_CLASSES for t in cls):
        sim = Simulator(terrain, seed=1, camera=False)
        ro = sim.run(WanderDriver(sim.robot, sim.world.bounds, seed=1), 20.0, keep_history=True)
        hist = {k: ro.history[:, i] for i, k in enumerate(HISTORY_FIELDS)}
        imu = simulate_imu(
            hist,
            sim.world,
            sim.robot,
            make_profiles(sim.world, sim.robot, sim.rngs["profile"]),
            sim.rngs["imu"],
        )
        assert 0.2 < np.abs(ro.twist[:, 0]).mean() < 0.6  # driving speeds
        energy[terrain] = sum(_band_energy(imu.gyro[200:, k], 200.0, 0.5, 12.0) for k in (0, 1))
    for smoother, rougher in itertools.pairwise(ROUGHNESS_CLASSES):
        top = max(energy[t] for t in smoother)
        assert top * 1.5 < min(energy[t] for t in rougher), (smoother, rougher, energy)


def test_the_stream_over_a_growing_history_equals_the_whole_run_bit_for_bit():
    """ImuStream (the live sensors' IMU) fed a history that grows in uneven steps gives the very
    samples simulate_imu gives over the whole run, including across a terrain transition."""
    from vinet_lightning.sim.imu import ImuNoise, ImuStream, imu_times
    from vinet_lightning.sim.recorder import make_driver

    sim = Simulator("transition", seed=4, camera=False)
    driver = make_driver("wander", sim.robot, sim.world, seed=4)
    ro = sim.run(driver, 6.0, keep_history=True)
    hist = {k: ro.history[:, i] for i, k in enumerate(HISTORY_FIELDS)}
    n = len(imu_times(hist["t"][-1], sim.robot.imu.rate_hz))
    noise = ImuNoise.draw(n, np.random.default_rng(9))
    profiles = make_profiles(sim.world, sim.robot, np.random.default_rng(3))
    whole = simulate_imu(hist, sim.world, sim.robot, profiles, None, noise=noise)
    assert len(set(hist["terrain"].tolist())) > 1  # the run crosses a transition
    stream = ImuStream(sim.world, sim.robot, profiles, noise)
    parts, end, rng = [], 1, np.random.default_rng(0)
    while end < len(ro.history):
        end = min(len(ro.history), end + int(rng.integers(1, 40)))
        cut = {k: v[:end] for k, v in hist.items()}
        parts.append(stream.advance(cut, final=end == len(ro.history)))
    for field in ("t", "accel", "gyro", "quat"):
        got = np.concatenate([getattr(p, field) for p in parts])
        assert np.array_equal(got, getattr(whole, field)), field
