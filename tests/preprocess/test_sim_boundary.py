"""At a simulated terrain boundary the patch and the IMU window agree (the paper's pairing).

The robot drives straight across the concrete -> grass edge of the `transition` world. Each kept
sample's patch must show the terrain its label names (grass is green, concrete grey), and every
IMU sample of its window must be recorded while the robot is on that terrain, by the world's own
ground truth at the odometry poses. With run-time pairing (window ending at the frame) the same
check fails near the edge, which shows the test can tell.
"""

from __future__ import annotations

import numpy as np

from vinet_lightning.logs.streams import load_streams
from vinet_lightning.preprocess.samples import process_log


def _greenness(s, i):
    r, g, b = s.images[s.index["img"][i]].reshape(3, -1).mean(1)
    return g - (r + b) / 2


def _window_terrains(world, odom, t_pair, cfg, centred=True):
    k = np.arange(cfg.window)
    offs = (
        (k - (cfg.window - 1) / 2) / cfg.imu_rate_hz
        if centred
        else (k - cfg.window + 1) / cfg.imu_rate_hz
    )
    t = t_pair[:, None] + offs[None, :]
    x = np.interp(t, odom[:, 0], odom[:, 1])
    y = np.interp(t, odom[:, 0], odom[:, 2])
    return world.terrain_at(x, y)


def test_patch_and_imu_window_agree_at_boundary(sim_transition, prep):
    from vinet_lightning.sim.world import load_world

    world = load_world("transition")
    odom = load_streams(sim_transition).odom
    s = process_log(sim_transition, prep)
    lab = s.index["terrain"]
    assert {"concrete", "grass"} <= set(lab.tolist()) and len(s.index) >= 20
    green = np.array([_greenness(s, i) for i in range(len(s.index))])
    assert np.all(green[lab == "grass"] > 8) and np.all(green[lab == "concrete"] < 2)
    wt = _window_terrains(world, odom, s.index["t_pair"], prep)
    assert np.all(wt == lab[:, None])
    # at the edge: frames taken on concrete whose patch (and window) is grass
    x_frame = np.interp(s.index["t"], odom[:, 0], odom[:, 1])
    seen_ahead = (lab == "grass") & (
        world.terrain_at(x_frame, np.zeros_like(x_frame)) == "concrete"
    )
    assert seen_ahead.sum() >= 2
    # samples on both sides within 1.5 m of the edge
    assert np.any((lab == "concrete") & (x_frame > -1.5)) and np.any(
        (lab == "grass") & (x_frame < 1.5)
    )


def test_same_time_pairing_disagrees_at_boundary(sim_transition, prep):
    """The check above is not vacuous: windows ending at the frame miss the patch's terrain."""
    from vinet_lightning.sim.world import load_world

    world = load_world("transition")
    odom = load_streams(sim_transition).odom
    s = process_log(sim_transition, prep.replace(pairing={"mode": "same_time"}))
    green = np.array([_greenness(s, i) for i in range(len(s.index))])
    lab = s.index["terrain"]
    shows = np.where(green > 8, "grass", "concrete")
    assert np.any(shows != lab)
    wt = _window_terrains(world, odom, s.index["t_pair"], prep, centred=False)
    assert np.all(wt == lab[:, None])  # labels still follow the robot, only not the patch
