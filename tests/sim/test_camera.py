"""Camera geometry: ground points land on the predicted pixel; a texture marker renders there."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from vinet_lightning.errors import ConfigError
from vinet_lightning.sim.camera import CameraModel, GroundRenderer
from vinet_lightning.sim.robot import CameraConfig, load_robot
from vinet_lightning.sim.world import load_world


def test_homography_and_projection_agree_and_invert(robot):
    cam = CameraModel(robot)
    H = cam.ground_homography()
    pts = np.array([[0.8, 0.0], [1.0, 0.3], [0.5, -0.2]])
    uv_h = (H @ np.c_[pts, np.ones(3)].T).T
    uv_h = uv_h[:, :2] / uv_h[:, 2:]
    uv_p = cam.project(np.c_[pts, np.zeros(3)])
    np.testing.assert_allclose(uv_h, uv_p, atol=1e-9)
    gx, gy = cam.pixel_ground()
    for u, v in uv_p.round().astype(int):
        # the pixel's back-projected ground point is the original point (within a pixel's footprint)
        d = np.hypot(gx[v, u] - pts[:, 0], gy[v, u] - pts[:, 1]).min()
        assert d < 0.01


def test_straight_ahead_point_is_on_the_centre_column(robot):
    cam = CameraModel(robot)
    pitch = np.radians(robot.camera.pitch_deg)
    h = robot.camera.mount_xyz[2]
    # the optical axis hits the ground h / tan(pitch) ahead of the camera: the principal point
    x = robot.camera.mount_xyz[0] + h / np.tan(pitch)
    u, v = cam.project(np.array([[x, 0.0, 0.0]]))[0]
    assert u == pytest.approx(robot.camera.width / 2, abs=1e-6)
    assert v == pytest.approx(robot.camera.height / 2, abs=1e-6)
    # y left in base_link is image left
    assert cam.project(np.array([[x, 0.2, 0.0]]))[0, 0] < u


def test_ground_fills_the_frame_without_horizon(robot):
    gx, _ = CameraModel(robot).pixel_ground()
    assert gx.min() > 0.2 and gx.max() < 3.0  # every pixel sees ground ahead, nearby


def test_rendered_marker_appears_where_predicted():
    robot = load_robot()
    robot = dataclasses.replace(
        robot, camera=dataclasses.replace(robot.camera, noise_sigma=0.0, motion_blur=False)
    )
    world = load_world("concrete")
    n, res = robot.texture.tile_px, robot.texture.resolution_m
    tex = np.full((n, n, 3), 120, np.uint8)
    col, row = 300, 200  # marker centre in texture pixels -> world (col*res, row*res) mod period
    tex[row - 6 : row + 7, col - 6 : col + 7] = (255, 0, 0)
    rng = np.random.default_rng
    r = GroundRenderer(world, robot, rng(0), rng(1), rng(2), textures={"concrete": tex})
    marker_w = np.array([(col + 0.5) * res, (row + 0.5) * res])
    pose = (marker_w[0] - 0.9, marker_w[1] + 0.15, 0.2)  # marker about 0.9 m ahead
    img = r.render(0.0, *pose).astype(float)
    red = (img[..., 0] > 1.6 * img[..., 1]) & (img[..., 0] > 1.6 * img[..., 2])
    assert red.sum() > 4
    vs, us = np.nonzero(red)
    c, s = np.cos(pose[2]), np.sin(pose[2])
    d = marker_w - pose[:2]
    p_b = np.array([[c * d[0] + s * d[1], -s * d[0] + c * d[1], 0.0]])
    u_pred, v_pred = CameraModel(robot).project(p_b)[0]
    assert us.mean() + 0.5 == pytest.approx(u_pred, abs=1.5)
    assert vs.mean() + 0.5 == pytest.approx(v_pred, abs=1.5)


def test_camera_looking_at_the_horizon_is_refused():
    with pytest.raises(ConfigError, match="pitch_deg"):
        CameraConfig(pitch_deg=15.0)
    with pytest.raises(ConfigError, match="pitch_deg"):
        CameraConfig(pitch_deg=95.0)


def test_frames_show_the_terrain_the_map_has_ahead():
    """On a transition, each pixel shows the texture of the terrain the world map has at its
    ground point, and the bottom of the frame is the ground the robot is about to drive over."""
    robot = load_robot()
    robot = dataclasses.replace(
        robot, camera=dataclasses.replace(robot.camera, noise_sigma=0.0, motion_blur=False)
    )
    world = load_world("transition")  # concrete for x < 0, grass beyond an irregular edge
    n = robot.texture.tile_px
    red, blue = np.zeros((n, n, 3), np.uint8), np.zeros((n, n, 3), np.uint8)
    red[..., 0], blue[..., 2] = 200, 200
    rng = np.random.default_rng
    r = GroundRenderer(
        world, robot, rng(0), rng(1), rng(2), textures={"concrete": red, "grass": blue}
    )
    pose = (-0.8, 0.3, 0.1)  # the edge is about 0.8 m ahead
    img = r.render(0.0, *pose).astype(int)
    wx, wy = r.ground_points(*pose)
    truth = world.terrain_at(wx, wy)
    shown = np.where(img[..., 0] > img[..., 2], "concrete", "grass")
    assert (truth == "grass").mean() > 0.15 and (truth == "concrete").mean() > 0.15
    assert (shown == truth).mean() > 0.99
    # the bottom centre of the frame lies straight ahead, within a couple of robot lengths
    bx, by = CameraModel(robot).pixel_ground()
    h, w = bx.shape
    assert 0.2 < bx[h - 1, w // 2] < 1.0 and abs(by[h - 1, w // 2]) < 0.01
