"""Pinhole camera on the robot: intrinsics, mounting, the ground homography H = K[r1 r2 t], and a
renderer that looks the world's ground textures up through it (with lighting, blur, noise)."""

from __future__ import annotations

import math

import cv2
import numpy as np

from vinet_lightning.rotations import quat_from_matrix
from vinet_lightning.sim.robot import Robot
from vinet_lightning.sim.texture import make_texture, mip_levels, shading_map
from vinet_lightning.sim.world import World

__all__ = ["CameraModel", "GroundRenderer"]

_LEVELS = 3


class CameraModel:
    """Geometry of the mounted camera. base_link lies on the ground plane (z = 0, x forward,
    y left); the optical frame follows REP 103 (z forward, x right, y down)."""

    def __init__(self, robot: Robot):
        cfg = robot.camera
        self.width, self.height = cfg.width, cfg.height
        f = (cfg.width / 2) / math.tan(math.radians(cfg.hfov_deg) / 2)
        self.K = np.array([[f, 0, cfg.width / 2], [0, f, cfg.height / 2], [0, 0, 1.0]])
        p = math.radians(cfg.pitch_deg)
        # optical axes in a level body frame, then pitched down about +y (ROS: +pitch = nose down)
        r_opt = np.array([[0, 0, 1], [-1, 0, 0], [0, -1, 0]], dtype=float)
        r_pitch = np.array(
            [[math.cos(p), 0, math.sin(p)], [0, 1, 0], [-math.sin(p), 0, math.cos(p)]]
        )
        self.R_bc = r_pitch @ r_opt  # columns: optical axes expressed in base_link
        self.c_b = np.asarray(cfg.mount_xyz, dtype=float)  # camera centre in base_link

    @property
    def quaternion(self) -> tuple[float, float, float, float]:
        """Rotation base_link -> camera_optical_frame as (x, y, z, w) for /tf_static."""
        return quat_from_matrix(self.R_bc)

    def ground_homography(self) -> np.ndarray:
        """H (3x3) mapping ground points (X, Y, 1) in base_link to pixels: H = K [r1 r2 t]."""
        r_cb = self.R_bc.T
        t = -r_cb @ self.c_b
        return self.K @ np.column_stack([r_cb[:, 0], r_cb[:, 1], t])

    def project(self, points_b: np.ndarray) -> np.ndarray:
        """Pixels (u, v) of 3-D points in base_link, shape (N, 3) -> (N, 2)."""
        pc = (np.asarray(points_b, float) - self.c_b) @ self.R_bc  # = R_cb (p - c)
        uv = pc @ self.K.T
        return uv[:, :2] / uv[:, 2:3]

    def pixel_ground(self) -> tuple[np.ndarray, np.ndarray]:
        """Ground point (X, Y) in base_link seen by every pixel centre, each (H, W) float64."""
        u, v = np.meshgrid(np.arange(self.width) + 0.5, np.arange(self.height) + 0.5)
        rays = np.stack([u, v, np.ones_like(u)], -1) @ np.linalg.inv(self.K).T @ self.R_bc.T
        lam = -self.c_b[2] / rays[..., 2]  # rays all point below the horizon (checked in config)
        return self.c_b[0] + lam * rays[..., 0], self.c_b[1] + lam * rays[..., 1]

    def camera_info(self) -> dict:
        """sensor_msgs/CameraInfo fields (no distortion) without the header."""
        k = self.K
        p = np.hstack([k, np.zeros((3, 1))])
        return {
            "height": self.height,
            "width": self.width,
            "distortion_model": "plumb_bob",
            "d": [0.0] * 5,
            "k": k.ravel().tolist(),
            "r": np.eye(3).ravel().tolist(),
            "p": p.ravel().tolist(),
            "binning_x": 0,
            "binning_y": 0,
            "roi": {"x_offset": 0, "y_offset": 0, "height": 0, "width": 0, "do_rectify": False},
        }


class GroundRenderer:
    """Renders camera frames (RGB uint8) of the world's ground at robot poses.

    Each pixel's ground point in base_link is fixed by the mounting, so a frame is: rotate and
    translate those points by the pose, look the terrain up, sample the terrain's periodic texture
    at the mip level matching the pixel's ground footprint (cv2.remap), then apply the light map,
    lighting, white balance, motion blur and sensor noise.
    """

    def __init__(
        self,
        world: World,
        robot: Robot,
        tex_rng: np.random.Generator,
        light_rng: np.random.Generator,
        noise_rng: np.random.Generator,
        textures: dict[str, np.ndarray] | None = None,
    ):
        self.world, self.robot, self.cam = world, robot, CameraModel(robot)
        tcfg, lcfg = robot.texture, robot.lighting
        self.res, self.n = tcfg.resolution_m, tcfg.tile_px
        self.gx, self.gy = (a.astype(np.float32) for a in self.cam.pixel_ground())
        textures = textures or {}
        self.mips = [
            mip_levels(
                textures.get(t.name)
                if t.name in textures
                else make_texture(t.visual, self.n, self.res, tex_rng),
                _LEVELS,
            )
            for t in world.terrains
        ]
        # mip level per image row from the ground footprint of a pixel (grows towards the top)
        foot = np.maximum(
            np.abs(np.gradient(self.gx, axis=0)), np.abs(np.gradient(self.gy, axis=1))
        )
        level = np.clip(
            np.floor(np.log2(np.maximum(foot.max(axis=1) / self.res, 1.0))), 0, _LEVELS - 1
        )
        self.row_level = level.astype(int)
        self.light_res = 0.05
        self.light = shading_map(256, light_rng, light_rng.uniform(*lcfg.shadow_strength))
        self.gain = light_rng.uniform(*lcfg.gain)
        self.wb = (1.0 + lcfg.white_balance * light_rng.uniform(-1, 1, 3)).astype(np.float32)
        self.drift_phase = light_rng.uniform(0, 2 * np.pi, 2)
        self.drift, self.noise_rng = lcfg.drift, noise_rng
        # metres on the ground per pixel (vertical) at the image centre, for motion blur length
        c = self.cam.height // 2
        self.center_foot = float(
            abs(self.gx[c + 1, self.cam.width // 2] - self.gx[c, self.cam.width // 2])
        )

    def ground_points(self, x: float, y: float, yaw: float) -> tuple[np.ndarray, np.ndarray]:
        """World coordinates (float32, H x W) of every pixel's ground point at pose (x, y, yaw)."""
        x, y, c, s = float(x), float(y), math.cos(yaw), math.sin(yaw)
        return x + c * self.gx - s * self.gy, y + s * self.gx + c * self.gy

    def render(self, t: float, x: float, y: float, yaw: float, speed: float = 0.0) -> np.ndarray:
        """One RGB uint8 frame at time ``t`` and pose (x, y, yaw) driving at ``speed`` m/s."""
        wx, wy = self.ground_points(x, y, yaw)
        if len(self.mips) == 1:
            img = self._sample(0, wx, wy)
        else:
            idx = self.world.terrain_index_at(wx, wy)
            present = np.unique(idx)
            img = self._sample(int(present[0]), wx, wy)
            for k in present[1:]:
                m = idx == k
                img[m] = self._sample(int(k), wx, wy)[m]
        lx = np.mod(wx / self.light_res, 256).astype(np.float32)
        ly = np.mod(wy / self.light_res, 256).astype(np.float32)
        light = cv2.remap(self.light, lx, ly, cv2.INTER_LINEAR, borderMode=cv2.BORDER_WRAP)
        drift = 1.0 + self.drift * math.sin(0.21 * t + self.drift_phase[0]) * math.cos(
            0.07 * t + self.drift_phase[1]
        )
        img = img.astype(np.float32) * (light * (self.gain * drift))[..., None] * self.wb
        blur = self.robot.camera.exposure_s * abs(speed) / max(self.center_foot, 1e-6)
        if self.robot.camera.motion_blur and blur >= 1.5:
            k = int(round(blur))  # noqa: RUF046 (numpy 1.x round() gives a float)
            kernel = np.full((k, 1), 1.0 / k, np.float32)  # forward motion streaks vertically
            img = cv2.filter2D(img, -1, kernel, borderType=cv2.BORDER_REFLECT)
        sigma = self.robot.camera.noise_sigma
        if sigma > 0:
            img += sigma * self.noise_rng.standard_normal(img.shape, dtype=np.float32)
        return np.clip(img, 0, 255).astype(np.uint8)

    def _sample(self, k: int, wx: np.ndarray, wy: np.ndarray) -> np.ndarray:
        """Texture k sampled at world points, per-row mip level (uint8, H x W x 3)."""
        out = np.empty((*wx.shape, 3), np.uint8)
        for level in np.unique(self.row_level):
            rows = np.nonzero(self.row_level == level)[0]
            r0, r1 = rows[0], rows[-1] + 1
            tex = self.mips[k][level]
            n = tex.shape[0]
            scale = 1.0 / (self.res * (1 << level))
            mx = np.mod(wx[r0:r1] * scale, n).astype(np.float32)
            my = np.mod(wy[r0:r1] * scale, n).astype(np.float32)
            out[r0:r1] = cv2.remap(tex, mx, my, cv2.INTER_LINEAR, borderMode=cv2.BORDER_WRAP)
        return out
