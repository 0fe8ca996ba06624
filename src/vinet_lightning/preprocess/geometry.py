"""Camera geometry: static transforms, the pinhole model, and the ground-patch homography.

A patch is a metric square on the ground plane (z = ``ground_z`` in base_link), oriented with the
robot's heading on arrival: row 0 is the far edge, column 0 the left edge, so patches look like a
top-down view with the direction of travel up. Its pixels map to image pixels by the plane
homography ``H = K [R a, R b, R p0 + t]`` (a, b: ground steps per patch pixel; R, t: base→camera).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import cv2
import numpy as np

from vinet_lightning.rotations import quat_to_matrix

__all__ = [
    "Camera",
    "StaticTf",
    "arc_point",
    "patch_ground_points",
    "patch_homography",
    "patches_in_view",
    "plane_homography",
    "quat_to_matrix",
    "warp_patch",
]


class StaticTf:
    """A tree of static transforms (parent → child), composed along any chain of frames."""

    def __init__(self) -> None:
        self._edges: dict[str, tuple[str, np.ndarray]] = {}  # child -> (parent, 4x4 parent<-child)

    def add(self, parent: str, child: str, xyz: Any, quat_xyzw: Any) -> None:
        """Add (or replace) the transform of ``child`` in ``parent``."""
        m = np.eye(4)
        m[:3, :3] = quat_to_matrix(*quat_xyzw)
        m[:3, 3] = xyz
        self._edges[child.lstrip("/")] = (parent.lstrip("/"), m)

    def add_messages(self, msgs: list[tuple[int, Any]]) -> None:
        """Add every TransformStamped of TFMessage messages (later ones win)."""
        for _, msg in msgs:
            for tf in msg.transforms:
                tr, q = tf.transform.translation, tf.transform.rotation
                self.add(
                    tf.header.frame_id, tf.child_frame_id, (tr.x, tr.y, tr.z), (q.x, q.y, q.z, q.w)
                )

    def _to_root(self, frame: str) -> tuple[str, np.ndarray]:
        m = np.eye(4)
        seen = set()
        while frame in self._edges and frame not in seen:
            seen.add(frame)
            parent, e = self._edges[frame]
            m = e @ m
            frame = parent
        return frame, m

    def lookup(self, target: str, source: str) -> np.ndarray | None:
        """4x4 transform mapping points in ``source`` to ``target``; None if not connected."""
        target, source = target.lstrip("/"), source.lstrip("/")
        if target == source:
            return np.eye(4)
        rt, mt = self._to_root(target)
        rs, ms = self._to_root(source)
        if rt != rs:
            return None
        return np.linalg.inv(mt) @ ms


@dataclass
class Camera:
    """Pinhole camera with distortion, and its pose: ``r_cb``, ``t_cb`` map base → camera."""

    width: int
    height: int
    k: np.ndarray  # (3, 3)
    d: np.ndarray  # distortion coefficients (plumb_bob / rational_polynomial), maybe empty
    r_cb: np.ndarray  # (3, 3)
    t_cb: np.ndarray  # (3,)

    def __post_init__(self) -> None:
        # whether the lens model has non-zero distortion (patches then need a remap)
        self.distorted = bool(len(self.d)) and bool(np.any(np.abs(self.d) > 1e-12))

    def project(self, pts_base: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Image pixels (N, 2) of base-frame points (N, 3), and their depth along the axis."""
        pc = pts_base @ self.r_cb.T + self.t_cb
        z = pc[:, 2]
        if self.distorted:
            uv, _ = cv2.projectPoints(
                pc.reshape(-1, 1, 3), np.zeros(3), np.zeros(3), self.k, self.d
            )
            return uv.reshape(-1, 2), z
        with np.errstate(divide="ignore", invalid="ignore"):
            uvw = pc @ self.k.T
            return uvw[:, :2] / uvw[:, 2:3], z


def arc_point(
    x: np.ndarray, y: np.ndarray, yaw: np.ndarray, v: np.ndarray, w: np.ndarray, s: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The point and heading at arc length ``s`` along the circle of curvature w / v."""
    v, w, s = np.asarray(v, float), np.asarray(w, float), np.asarray(s, float)
    with np.errstate(divide="ignore", invalid="ignore"):
        kappa = np.where(np.abs(v) > 1e-6, w / np.where(np.abs(v) > 1e-6, v, 1.0), 0.0)
    dpsi = kappa * s
    small = np.abs(dpsi) < 1e-6
    safe_k = np.where(small, 1.0, kappa)
    fwd = np.where(small, s, np.sin(dpsi) / safe_k)
    left = np.where(small, 0.5 * kappa * s * s, (1 - np.cos(dpsi)) / safe_k)
    c, sn = np.cos(yaw), np.sin(yaw)
    return x + c * fwd - sn * left, y + sn * fwd + c * left, yaw + dpsi


def _patch_axes(cx: float, cy: float, psi: float, side: float, n: int) -> tuple[np.ndarray, ...]:
    """Ground point of patch pixel (0, 0)'s centre and the steps per column (a) and row (b)."""
    f = np.array([math.cos(psi), math.sin(psi), 0.0])
    lft = np.array([-math.sin(psi), math.cos(psi), 0.0])
    step = side / n
    a = -lft * step  # +column: to the right
    b = -f * step  # +row: towards the robot
    p0 = np.array([cx, cy, 0.0]) + f * (side / 2 - step / 2) + lft * (side / 2 - step / 2)
    return p0, a, b


def patch_ground_points(cx: float, cy: float, psi: float, side: float, n: int) -> np.ndarray:
    """Ground points (n, n, 3) of every patch pixel centre (patch frame = base frame here)."""
    p0, a, b = _patch_axes(cx, cy, psi, side, n)
    j, i = np.meshgrid(np.arange(n), np.arange(n))
    return p0 + j[..., None] * a + i[..., None] * b


def plane_homography(
    cam: Camera, cx: float, cy: float, psi: float, side: float, n: int, ground_z: float
) -> np.ndarray:
    """Homography (3, 3) from patch pixels to (undistorted) image pixels."""
    p0, a, b = _patch_axes(cx, cy, psi, side, n)
    p0 = p0 + np.array([0.0, 0.0, ground_z])
    r, t = cam.r_cb, cam.t_cb
    return cam.k @ np.stack([r @ a, r @ b, r @ p0 + t], axis=1)


def patch_homography(
    cam: Camera, cx: float, cy: float, psi: float, side: float, n: int, ground_z: float
) -> tuple[np.ndarray, bool]:
    """Homography (3, 3) from patch pixels to image pixels, and whether the patch is in view.

    (cx, cy, psi): patch centre and heading in the base frame of the frame's time.
    In view: all four corners in front of the camera and inside the image.
    """
    h = plane_homography(cam, cx, cy, psi, side, n, ground_z)
    p0, a, b = _patch_axes(cx, cy, psi, side, n)
    p0 = p0 + np.array([0.0, 0.0, ground_z])
    corners = p0 + np.array([[0, 0], [n - 1, 0], [0, n - 1], [n - 1, n - 1]]) @ np.stack([a, b])
    corners = corners + np.outer([-0.5, 0.5, -0.5, 0.5], a) + np.outer([-0.5, -0.5, 0.5, 0.5], b)
    uv, z = cam.project(corners)
    inside = bool(
        np.all(z > 1e-3)
        and np.all(np.isfinite(uv))
        and np.all(uv[:, 0] >= -0.5)
        and np.all(uv[:, 0] <= cam.width - 0.5)
        and np.all(uv[:, 1] >= -0.5)
        and np.all(uv[:, 1] <= cam.height - 0.5)
    )
    return h, inside


def patches_in_view(
    cam: Camera, cx: np.ndarray, cy: np.ndarray, psi: np.ndarray, side: float, ground_z: float
) -> np.ndarray:
    """Vectorised in-view test of many candidate patches (centres and headings in base_link):
    all four outer corners in front of the camera and inside the image (as patch_homography)."""
    cx, cy, psi = (np.atleast_1d(np.asarray(a, dtype=float)) for a in (cx, cy, psi))
    f = np.stack([np.cos(psi), np.sin(psi)], -1)  # (K, 2)
    lft = np.stack([-np.sin(psi), np.cos(psi)], -1)
    h = side / 2
    signs = np.array([[1, 1], [1, -1], [-1, 1], [-1, -1]], dtype=float)  # (front, left) corners
    xy = np.stack([cx, cy], -1)[:, None, :] + h * (
        signs[None, :, :1] * f[:, None, :] + signs[None, :, 1:] * lft[:, None, :]
    )
    pts = np.concatenate([xy, np.full((*xy.shape[:2], 1), ground_z)], -1).reshape(-1, 3)
    uv, z = cam.project(pts)
    uv, z = uv.reshape(-1, 4, 2), z.reshape(-1, 4)
    ok = (z > 1e-3) & np.isfinite(uv).all(-1)
    ok &= (uv[..., 0] >= -0.5) & (uv[..., 0] <= cam.width - 0.5)
    ok &= (uv[..., 1] >= -0.5) & (uv[..., 1] <= cam.height - 0.5)
    return ok.all(-1)


def warp_patch(
    img: np.ndarray,
    cam: Camera,
    h: np.ndarray,
    cx: float,
    cy: float,
    psi: float,
    side: float,
    n: int,
    ground_z: float,
) -> np.ndarray:
    """The (n, n, C) top-down patch: a perspective warp, or a remap when the lens distorts."""
    if not cam.distorted:
        return cv2.warpPerspective(
            img,
            h,
            (n, n),
            flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
            borderMode=cv2.BORDER_REPLICATE,
        )
    pts = patch_ground_points(cx, cy, psi, side, n).reshape(-1, 3) + np.array([0, 0, ground_z])
    uv, _ = cam.project(pts)
    mx = uv[:, 0].reshape(n, n).astype(np.float32)
    my = uv[:, 1].reshape(n, n).astype(np.float32)
    return cv2.remap(img, mx, my, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
