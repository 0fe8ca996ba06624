"""One log → aligned samples: (128×128 ground patch, 60×8 IMU+PWM window, terrain, times).

The paper (Implementation Details): "We sample a patch of size 128×128 along the expected
trajectory based on the current velocity and heading, and extract the corresponding IMU while the
robot navigates near that image patch region." Every frame that cannot give such a sample is
dropped under a named reason and counted; nothing is padded or guessed.
"""

from __future__ import annotations

import dataclasses
import math
import struct
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from vinet_lightning.errors import LogError
from vinet_lightning.logs.reader import LogData, read_log
from vinet_lightning.logs.semantic import load_sidecar
from vinet_lightning.logs.streams import extract_streams, msg_time_ns
from vinet_lightning.logs.topics import TopicMap, load_topic_map
from vinet_lightning.preprocess.geometry import (
    Camera,
    StaticTf,
    arc_point,
    patches_in_view,
    plane_homography,
    quat_to_matrix,
    warp_patch,
)
from vinet_lightning.preprocess.images import decode_image
from vinet_lightning.preprocess.resample import ImuResampler, hold, window_times
from vinet_lightning.preprocess.settings import PrepConfig

__all__ = [
    "INDEX_DTYPE",
    "LogSamples",
    "RunTimeSample",
    "frame_patch",
    "frame_pose",
    "imu_pwm_windows",
    "imu_resampler",
    "process_log",
    "rotate_imu",
    "run_time_sample",
    "sensor_models",
]

INDEX_DTYPE = np.dtype(
    [
        ("t", "f8"),
        ("t_pair", "f8"),
        ("terrain", "U32"),
        ("img", "i8"),
        ("has_pwm", "?"),
        ("dist", "f4"),
        ("speed", "f4"),
    ]
)
_ODOM_MAX_GAP_S = 0.25  # frame times farther than this from any odometry message: no pose


@dataclass
class LogSamples:
    """The samples of one log, what was dropped and why, and what was learnt about the log."""

    images: np.ndarray  # (M, 3, P, P) uint8 RGB
    imu: np.ndarray  # (N, D, 6+k) float32: ax ay az wx wy wz (base_link), k pwm_fields (L, R)
    index: np.ndarray  # (N,) INDEX_DTYPE; index["img"] is the row in images, -1 for IMU-only
    frames: int = 0
    dropped: dict[str, int] = field(default_factory=dict)
    examples: dict[str, str] = field(default_factory=dict)  # reason -> first occurrence
    info: dict[str, Any] = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)


class _Drops:
    def __init__(self, path: Path) -> None:
        self.path, self.counts, self.examples = path, Counter(), {}

    def add(self, reason: str, topic: str, t: float, n: int = 1) -> None:
        self.counts[reason] += n
        self.examples.setdefault(reason, f"{self.path}: topic {topic} at t={t:.3f} s")


def process_log(path: str | Path, cfg: PrepConfig, tmap: TopicMap | None = None) -> LogSamples:
    """Read and preprocess one log into samples (see module docstring); LogError when unusable."""
    path = Path(path)
    tmap = tmap or load_topic_map(cfg.topics)
    log = read_log(path, set(tmap.streams().values()))
    st = extract_streams(log, tmap, require=("odom", "imu"))
    drops = _Drops(path)
    tf = StaticTf()
    if tmap.tf_static:
        tf.add_messages(log.messages.get(tmap.tf_static, []))
    imu = imu_resampler(
        st.imu, _imu_rotation(log, tmap, tf) if cfg.rotate_imu_to_base else None, cfg
    )
    sidecar = load_sidecar(cfg.labels.sidecar) if cfg.labels.sidecar else None
    sem = st.semantic(sidecar)
    frames = log.messages.get(tmap.image, []) if tmap.image else []
    info: dict[str, Any] = {
        "kind": log.kind,
        "duration_s": float(st.odom[-1, 0] - st.odom[0, 0]),
        "label_source": sem.source,
        "imu_gaps": imu.n_gaps,
        "imu_only": not frames,
    }
    p = cfg.patch
    if frames:
        cams = _cameras(log, tmap, tf, frames)
        header = tmap.time_base == "header"
        t_f = _frame_times(frames, header)
        order = np.argsort(t_f, kind="stable")
        anchors, keep_rows, extra = _frame_anchors(
            t_f, order, st.odom, cams, cfg, drops, tmap.image
        )
        img_type = log.types[tmap.image]
    else:
        anchors, keep_rows, extra = _imu_only_anchors(st.odom, cfg, drops, tmap.imu)
        img_type = ""
    # IMU (+PWM) windows
    centred = cfg.pairing.mode == "nearest" and bool(frames)
    t_pair = anchors
    times, win, ok, pwm, pwm_ok = imu_pwm_windows(imu, st.pwm, t_pair, cfg, centred)
    names = sem.at(t_pair)
    win_names = sem.at(times)
    good = np.ones(len(anchors), dtype=bool)
    topic_ref = tmap.image if frames else tmap.imu
    for i in range(len(anchors)):
        if not ok[i]:
            edge = len(st.imu) == 0 or times[i, 0] < st.imu[0, 0] or times[i, -1] > st.imu[-1, 0]
            drops.add("imu_window_past_log_edge" if edge else "imu_gap", tmap.imu, t_pair[i])
            good[i] = False
        elif names[i] == "":
            drops.add("no_terrain_label", tmap.terrain or "(labels)", t_pair[i])
            good[i] = False
        elif cfg.labels.drop_mixed and np.any(win_names[i] != names[i]):
            drops.add("mixed_terrain", topic_ref, t_pair[i])
            good[i] = False
    sel = np.flatnonzero(good)
    # decode and warp only the frames that survived every check (the expensive step)
    n = p.size_px
    images = np.zeros((len(sel) if frames else 0, 3, n, n), dtype=np.uint8)
    img_row = np.full(len(sel), -1, dtype=np.int64)
    if frames:
        ok_img = np.ones(len(sel), dtype=bool)
        for j, i in enumerate(sel):
            _, msg = frames[keep_rows[i]]
            cam, (cx, cy, psi), h = extra[i][:3]
            try:
                images[j] = _patch(msg, img_type, cam, h, cx, cy, psi, p)
                img_row[j] = j
            except ValueError as exc:
                drops.add("image_decode_error", tmap.image, anchors[i])
                drops.examples.setdefault("image_decode_error_detail", str(exc))
                ok_img[j] = False
        keep = np.flatnonzero(ok_img)
        sel, images, img_row = sel[keep], images[keep], np.arange(len(keep))
    imu_out = np.concatenate([win[sel], pwm[sel]], axis=2).astype(np.float32)
    index = np.zeros(len(sel), dtype=INDEX_DTYPE)
    index["t"] = [extra[i][4] for i in sel] if frames else anchors[sel]
    index["t_pair"] = t_pair[sel]
    index["terrain"] = names[sel]
    index["img"] = img_row
    index["has_pwm"] = pwm_ok[sel]
    index["dist"] = [extra[i][3] for i in sel] if frames else 0.0
    index["speed"] = np.interp(t_pair[sel], st.odom[:, 0], st.odom[:, 4]) if len(sel) else 0.0
    info["terrains"] = sorted(set(index["terrain"].tolist()))
    return LogSamples(
        images=images,
        imu=imu_out,
        index=index,
        frames=len(frames) or len(anchors),
        dropped=dict(drops.counts),
        examples=drops.examples,
        info=info,
        warnings=list(log.warnings),
    )


def imu_resampler(imu: np.ndarray, r_bi: np.ndarray | None, cfg: PrepConfig) -> ImuResampler:
    """IMU rows (N, 7) t, ax, ay, az, wx, wy, wz in the sensor frame → base_link (rotation
    ``r_bi`` base <- imu; None keeps the sensor axes) → filtered, resampled per ``cfg``."""
    vals = imu[:, 1:].copy()
    if r_bi is not None:
        vals = rotate_imu(vals, r_bi)
    return ImuResampler(
        imu[:, 0],
        vals,
        cfg.imu_rate_hz,
        cfg.max_imu_gap_s,
        cfg.filter_order,
        cfg.cutoff_ratio,
        cfg.imu_filter,
    )


def imu_pwm_windows(
    imu: ImuResampler, pwm: np.ndarray, anchors: np.ndarray, cfg: PrepConfig, centred: bool
) -> tuple[np.ndarray, ...]:
    """Window times (M, D), IMU windows (M, D, 6) and their validity, PWM (rows t, then k
    fields: left, right by default) held at the same times (M, D, k) and its validity, for
    pairing times ``anchors``."""
    times = window_times(
        np.asarray(anchors, dtype=np.float64), cfg.window, cfg.imu_rate_hz, centred
    )
    win, ok = imu.sample(times)
    pw, pw_ok = hold(pwm[:, 0], pwm[:, 1:], times)
    return times, win, ok, pw, pw_ok


@dataclass
class RunTimeSample:
    """What the robot has at run time for one frame (``same_time`` pairing): the network's
    inputs as the cache stores them, or the reason there is no sample."""

    t: float  # frame time (s)
    patch: np.ndarray | None = None  # (3, P, P) uint8 RGB
    imu: np.ndarray | None = None  # (D, 8) float32: IMU in base_link + PWM, not normalised
    reason: str | None = None  # why not (process_log's drop reasons)
    patch_pose: tuple[float, float, float] | None = None  # patch centre x, y, heading in base_link


def run_time_sample(
    t_frame: float,
    frame_msg: Any,
    img_type: str,
    cam: Camera,
    odom: np.ndarray,
    imu: np.ndarray,
    pwm: np.ndarray,
    cfg: PrepConfig,
    r_bi: np.ndarray | None = None,
) -> RunTimeSample:
    """One frame's sample from the streams received so far, exactly as :func:`process_log`
    builds it with ``pairing.mode: same_time`` (patch from odometry v, ω and heading at the
    frame's time; IMU window ending at it, PWM held). Streams are :class:`Streams` arrays
    (``odom`` (N, 6), ``imu`` (N, 7) in the sensor frame, ``pwm`` (N, 3)); ``r_bi`` rotates the
    IMU to base_link when ``cfg.rotate_imu_to_base``. Terrain labels are not needed."""

    if cfg.pairing.mode != "same_time":
        cfg = dataclasses.replace(cfg, pairing=dataclasses.replace(cfg.pairing, mode="same_time"))
    pose = frame_pose(t_frame, cam, odom, cfg)
    if isinstance(pose, str):
        return RunTimeSample(float(t_frame), reason=pose)
    anchors = np.array([float(t_frame)])
    res = imu_resampler(imu, r_bi if cfg.rotate_imu_to_base else None, cfg)
    times, win, ok, pw, pw_ok = imu_pwm_windows(res, pwm, anchors, cfg, centred=False)
    if not ok[0]:
        edge = len(imu) == 0 or times[0, 0] < imu[0, 0] or times[0, -1] > imu[-1, 0]
        return RunTimeSample(
            float(t_frame), reason="imu_window_past_log_edge" if edge else "imu_gap"
        )
    if not pw_ok[0]:
        return RunTimeSample(float(t_frame), reason="no_pwm")
    (cx, cy, psi), h = pose
    try:
        patch = frame_patch(frame_msg, img_type, cam, h, (cx, cy, psi), cfg)
    except ValueError:
        return RunTimeSample(float(t_frame), reason="image_decode_error")
    window = np.concatenate([win[0], pw[0]], axis=1).astype(np.float32)
    return RunTimeSample(float(t_frame), patch=patch, imu=window, patch_pose=(cx, cy, psi))


def frame_pose(
    t_frame: float, cam: Camera, odom: np.ndarray, cfg: PrepConfig
) -> tuple[tuple[float, float, float], np.ndarray] | str:
    """Where a frame's patch lies at run time, as :func:`process_log` places it (odometry v, ω
    at the frame's time, the fit-in-view candidates): ((x, y, heading) of the patch centre in
    base_link, its homography), or the drop reason. ``odom`` (N, 6) rows t, x, y, yaw, v, w
    around the frame's time (a recent tail is enough: only v, ω at ``t_frame`` matter)."""

    if cfg.pairing.mode != "same_time":
        cfg = dataclasses.replace(cfg, pairing=dataclasses.replace(cfg.pairing, mode="same_time"))
    if len(odom) < 2:
        return "no_odometry"
    drops = _Drops(Path("(run time)"))
    t_f = np.array([float(t_frame)])
    anchors, _, extra = _frame_anchors(t_f, np.array([0]), odom, [cam], cfg, drops, "image")
    if not len(anchors):
        return next(iter(drops.counts))
    return extra[0][1], extra[0][2]


def frame_patch(
    frame_msg: Any,
    img_type: str,
    cam: Camera,
    h: np.ndarray,
    pose: tuple[float, float, float],
    cfg: PrepConfig,
) -> np.ndarray:
    """Decode one frame and warp its patch at ``pose`` (from :func:`frame_pose`) → (3, P, P)
    RGB uint8, as the cache stores it; ValueError when the image cannot be decoded."""
    return _patch(frame_msg, img_type, cam, h, *pose, cfg.patch)


def sensor_models(log: LogData, tmap: TopicMap) -> tuple[list[Camera], np.ndarray | None]:
    """The camera model in force for each frame of ``tmap.image`` (as :func:`process_log` reads
    them: CameraInfo, /tf_static or the topic map's extrinsics) and the IMU rotation base <- imu
    (None when the log has no IMU messages)."""
    tf = StaticTf()
    if tmap.tf_static:
        tf.add_messages(log.messages.get(tmap.tf_static, []))
    frames = log.messages.get(tmap.image, []) if tmap.image else []
    cams = _cameras(log, tmap, tf, frames) if frames else []
    return cams, _imu_rotation(log, tmap, tf)


def rotate_imu(vals: np.ndarray, r_bi: np.ndarray) -> np.ndarray:
    """IMU rows (N, 6) accel, gyro → rotated by ``r_bi`` (base <- imu), element by element so
    that a row's result does not depend on how many rows are rotated together (the robot
    rotates a few at a time, the cache a whole log: bit-identical)."""
    out = vals.copy()
    for a in (0, 3):
        v = vals[:, a : a + 3]
        for i in range(3):
            out[:, a + i] = v[:, 0] * r_bi[i, 0] + v[:, 1] * r_bi[i, 1] + v[:, 2] * r_bi[i, 2]
    return out


def _imu_rotation(log: LogData, tmap: TopicMap, tf: StaticTf) -> np.ndarray:
    msgs = log.messages.get(tmap.imu, [])
    frame = str(msgs[0][1].header.frame_id) if msgs else tmap.base_frame
    m = tf.lookup(tmap.base_frame, frame) if frame else None
    if m is not None:
        return m[:3, :3]
    if tmap.imu_extrinsics is not None:
        return quat_to_matrix(*tmap.imu_extrinsics.quat_xyzw)
    if frame and frame.lstrip("/") != tmap.base_frame:
        log.warn(
            f"topic {tmap.imu}: no transform {tmap.base_frame} -> {frame} in {tmap.tf_static} nor "
            "imu_extrinsics in the topic map; IMU kept in its own axes"
        )
    return np.eye(3)


def _cameras(log: LogData, tmap: TopicMap, tf: StaticTf, frames: list) -> list[Camera]:
    """The camera model in force for each frame (nearest CameraInfo; extrinsics from tf)."""
    infos = log.messages.get(tmap.camera_info, []) if tmap.camera_info else []
    frame_id = str(getattr(frames[0][1].header, "frame_id", "") or "")
    if not frame_id and infos:
        frame_id = str(infos[0][1].header.frame_id)
    m = tf.lookup(frame_id, tmap.base_frame) if frame_id else None
    if m is None:
        if tmap.camera_extrinsics is None:
            raise LogError(
                f"{log.path}: no transform {tmap.base_frame} -> {frame_id or '(camera frame)'} in "
                f"{tmap.tf_static} (topic of {tmap.image}); record /tf_static or set "
                "camera_extrinsics in the topic map"
            )
        e = tmap.camera_extrinsics
        mb = np.eye(4)
        mb[:3, :3] = quat_to_matrix(*e.quat_xyzw)
        mb[:3, 3] = e.xyz
        m = np.linalg.inv(mb)
    r_cb, t_cb = m[:3, :3], m[:3, 3]
    if infos:
        raw = log.raw.get(tmap.camera_info)
        t_i = np.array([t for t, _ in raw] if raw else [t for t, _ in infos], dtype=np.int64)
        models: dict[Any, Camera] = {}
        by_payload: dict[bytes, Camera] = {}
        out = []
        for t, _ in frames.raw if hasattr(frames, "raw") else frames:
            j = int(np.clip(np.searchsorted(t_i, t), 0, len(infos) - 1))
            if j > 0 and abs(t_i[j - 1] - t) < abs(t_i[j] - t):
                j -= 1
            # CameraInfo repeats with new stamps: decode only payloads not seen before
            body = _after_header(raw[j][1]) if raw else None
            if body is not None and body in by_payload:
                out.append(by_payload[body])
                continue
            ci = infos[j][1]
            key = (int(ci.width), int(ci.height), tuple(ci.k), tuple(ci.d))
            if key not in models:
                if not any(key[2]):
                    raise LogError(f"{log.path}: topic {tmap.camera_info}: all-zero K matrix")
                models[key] = Camera(
                    key[0],
                    key[1],
                    np.array(key[2], float).reshape(3, 3),
                    np.array(key[3], float),
                    r_cb,
                    t_cb,
                )
            if body is not None:
                by_payload[body] = models[key]
            out.append(models[key])
        return out
    if tmap.camera_intrinsics is None:
        raise LogError(
            f"{log.path}: topic {tmap.camera_info} (camera info) has no messages but "
            f"{tmap.image} has {len(frames)} frames; record the camera info or set "
            "camera_intrinsics in the topic map"
        )
    ci = tmap.camera_intrinsics
    cam = Camera(
        ci.width, ci.height, np.array(ci.k, float).reshape(3, 3), np.array(ci.d, float), r_cb, t_cb
    )
    return [cam] * len(frames)


def _frame_times(frames: Any, header: bool) -> np.ndarray:
    """Frame times (s) without decoding the images when the payloads are at hand."""
    raw = getattr(frames, "raw", None)
    if raw is None or (header and any(len(d) < 12 or d[1] != 1 for _, d in raw)):
        return np.array([msg_time_ns(m, t, header) * 1e-9 for t, m in frames])
    if not header:
        return np.array([t for t, _ in raw], dtype=np.int64) * 1e-9
    out = []
    for t, d in raw:
        sec, nsec = struct.unpack_from("<iI", d, 4)
        ns = sec * 1_000_000_000 + nsec
        out.append(ns if ns > 0 else t)
    return np.array(out, dtype=np.int64) * 1e-9


def _after_header(payload: bytes) -> bytes | None:
    """A little-endian CDR message's bytes after its std_msgs/Header (None if not parseable)."""
    if len(payload) < 16 or payload[1] != 1:
        return None
    (n,) = struct.unpack_from("<I", payload, 12)
    return payload[16 + n :] if 16 + n <= len(payload) else None


def _odom_at(odom: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, ...]:
    """Interpolated x, y, yaw, v, w at t, and whether an odometry message is close enough."""
    ot = odom[:, 0]
    yaw = np.unwrap(odom[:, 3])
    cols = [np.interp(t, ot, c) for c in (odom[:, 1], odom[:, 2], yaw, odom[:, 4], odom[:, 5])]
    j = np.clip(np.searchsorted(ot, t), 1, len(ot) - 1)
    near = np.minimum(np.abs(ot[j] - t), np.abs(ot[j - 1] - t))
    inside = (t >= ot[0]) & (t <= ot[-1]) & (near <= _ODOM_MAX_GAP_S)
    return (*cols, inside)


def _frame_anchors(
    t_f: np.ndarray,
    order: np.ndarray,
    odom: np.ndarray,
    cams: list[Camera],
    cfg: PrepConfig,
    drops: _Drops,
    topic: str,
) -> tuple[np.ndarray, list[int], list]:
    """Per usable frame: the pairing time, the frame's row, and (camera, patch pose, H, dist, t)."""
    p, pr = cfg.patch, cfg.pairing
    x, y, yaw, v, w, inside = _odom_at(odom, t_f)
    s_nom = np.clip(np.abs(v) * p.lookahead_s, p.min_lookahead_m, p.max_lookahead_m)
    # with fit_in_view, other arc lengths in [min, max] (nearest to the nominal first) are tried
    # when the nominal patch leaves the image: a slow robot's patch moves out from under the
    # camera's lower edge, a turning robot's patch back towards the image centre
    grid = np.linspace(
        p.min_lookahead_m,
        p.max_lookahead_m,
        max(2, round((p.max_lookahead_m - p.min_lookahead_m) / 0.05) + 1),
    )
    # candidate arc lengths per frame (nominal first, then the others nearest first) and their
    # patch poses in base_link at the frame's time, tested for view all at once
    if p.fit_in_view:
        rank = np.argsort(np.abs(grid[None, :] - s_nom[:, None]), axis=1, kind="stable")
        cands = np.concatenate([s_nom[:, None], grid[rank]], axis=1)
    else:
        cands = s_nom[:, None]
    m, kc = cands.shape
    zero = np.zeros((m, kc))
    qx, qy, qpsi = arc_point(
        zero, zero, zero, np.repeat(v[:, None], kc, 1), np.repeat(w[:, None], kc, 1), cands
    )
    fit = np.zeros((m, kc), dtype=bool)
    for cam in {id(c): c for c in cams}.values():
        rows_c = np.flatnonzero([c is cam for c in cams])
        fit[rows_c] = patches_in_view(
            cam, qx[rows_c].ravel(), qy[rows_c].ravel(), qpsi[rows_c].ravel(), p.side_m, p.ground_z
        ).reshape(-1, kc)
    ot, ox, oy = odom[:, 0], odom[:, 1], odom[:, 2]
    anchors, rows, extra = [], [], []
    for i in order:
        if not inside[i]:
            drops.add("no_odometry", topic, t_f[i])
            continue
        if abs(v[i]) < p.min_speed:
            drops.add("standing_still", topic, t_f[i])
            continue
        fits = fit[i]
        in_view = bool(fits.any())
        if in_view:
            k = int(np.argmax(fits))  # the first candidate that fits: nominal, then nearest
            rel = (float(qx[i, k]), float(qy[i, k]), float(qpsi[i, k]))
            h = plane_homography(cams[i], *rel, p.side_m, p.size_px, p.ground_z)
            c, sn = math.cos(yaw[i]), math.sin(yaw[i])
            px, py = x[i] + c * rel[0] - sn * rel[1], y[i] + sn * rel[0] + c * rel[1]
        if not in_view:
            drops.add("patch_outside_image", topic, t_f[i])
            continue
        dist = 0.0
        t_pair = t_f[i]
        if pr.mode == "nearest":
            t_pair, dist = _closest_pass(
                ot, ox, oy, t_f[i], float(px), float(py), pr.max_distance_m, pr.max_search_s
            )
            if t_pair is None:
                # still closing in when odometry ends: the log is too short, not a miss
                reason = "log_ends_before_patch" if dist < 0 else "patch_not_reached"
                drops.add(reason, topic, t_f[i])
                continue
        anchors.append(t_pair)
        rows.append(int(i))
        extra.append((cams[i], rel, h, dist, float(t_f[i])))
    return np.asarray(anchors, dtype=np.float64), rows, extra


def _closest_pass(
    ot: np.ndarray,
    ox: np.ndarray,
    oy: np.ndarray,
    t: float,
    cx: float,
    cy: float,
    bound: float,
    horizon: float,
) -> tuple[float | None, float]:
    """Time the odometry first passes closest to (cx, cy) after t (within ``bound`` m).

    Not reached: (None, min distance), or (None, -1.0) when the robot was still approaching
    the centre when odometry ended (a log too short for this frame).
    """
    a, b = np.searchsorted(ot, [t, t + horizon])
    if b - a < 2:
        return None, -1.0 if b >= len(ot) else math.inf
    d = np.hypot(ox[a:b] - cx, oy[a:b] - cy)
    near = np.flatnonzero(d <= bound)
    if len(near) == 0:
        if b >= len(ot) and d[-1] <= d.min() + 1e-9:
            return None, -1.0
        return None, float(d.min())
    k = int(near[0])
    while k + 1 < len(d) and d[k + 1] <= d[k]:
        k += 1
    # refine on the neighbouring segments: project the centre onto them
    best_t, best_d = float(ot[a + k]), float(d[k])
    for j in (k - 1, k):
        if 0 <= j < len(d) - 1:
            p0 = np.array([ox[a + j], oy[a + j]])
            seg = np.array([ox[a + j + 1], oy[a + j + 1]]) - p0
            ll = float(seg @ seg)
            u = 0.0 if ll == 0 else float(np.clip((np.array([cx, cy]) - p0) @ seg / ll, 0, 1))
            dd = float(np.hypot(*(p0 + u * seg - (cx, cy))))
            if dd < best_d:
                best_d, best_t = dd, float(ot[a + j] + u * (ot[a + j + 1] - ot[a + j]))
    return best_t, best_d


def _imu_only_anchors(
    odom: np.ndarray, cfg: PrepConfig, drops: _Drops, topic: str
) -> tuple[np.ndarray, list[int], list]:
    """Anchors every ``imu_only_stride_s`` while the robot moves (logs without a camera)."""
    t = np.arange(odom[0, 0], odom[-1, 0], cfg.imu_only_stride_s)
    _, _, _, v, _, inside = _odom_at(odom, t)
    moving = inside & (np.abs(v) >= cfg.patch.min_speed)
    for reason, mask in (("no_odometry", ~inside), ("standing_still", inside & ~moving)):
        if mask.any():
            drops.add(reason, topic, float(t[mask][0]), int(mask.sum()))
    return t[moving], [], []


def _patch(
    msg: Any, msgtype: str, cam: Camera, h: np.ndarray, cx: float, cy: float, psi: float, p: Any
) -> np.ndarray:
    """Decode one frame (reduced when the patch allows) and warp it → (3, P, P) RGB uint8."""
    import cv2

    r = _reduce_factor(cam, h, p.size_px) if p.jpeg_reduce and not cam.distorted else 1
    img = decode_image(msg, msgtype, r)
    hh, ww = img.shape[:2]
    if r > 1 and (abs(ww * r - cam.width) > r or abs(hh * r - cam.height) > r):
        raise ValueError(
            f"reduced image {ww}x{hh} does not match CameraInfo {cam.width}x{cam.height}"
        )
    if r == 1 and (ww != cam.width or hh != cam.height):
        raise ValueError(f"image {ww}x{hh} differs from CameraInfo {cam.width}x{cam.height}")
    if r > 1:
        sc = np.array([[1 / r, 0, 0.5 / r - 0.5], [0, 1 / r, 0.5 / r - 0.5], [0, 0, 1]])
        h = sc @ h
    patch = warp_patch(img, cam, h, cx, cy, psi, p.side_m, p.size_px, p.ground_z)
    return cv2.cvtColor(patch, cv2.COLOR_BGR2RGB).transpose(2, 0, 1)


def _reduce_factor(cam: Camera, h: np.ndarray, n: int) -> int:
    """Largest JPEG scale-down keeping >= 1.5 source pixels per patch pixel along every edge."""
    c = np.array([[0, 0, 1], [n - 1, 0, 1], [0, n - 1, 1], [n - 1, n - 1, 1]], dtype=float) @ h.T
    uv = c[:, :2] / c[:, 2:3]
    edges = [uv[1] - uv[0], uv[3] - uv[2], uv[2] - uv[0], uv[3] - uv[1]]
    ratio = min(float(np.hypot(*e)) for e in edges) / (n - 1)
    r = 1
    while r < 8 and ratio / (2 * r) >= 1.5:
        r *= 2
    return r
