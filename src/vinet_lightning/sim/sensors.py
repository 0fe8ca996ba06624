"""The simulated sensors' clock and messages: what the recorder writes and the live sensors serve.

One place for the time base of every simulated log (:data:`START_NS`, :func:`stamp_ns`), the
columns of the physics history the sensors are made from (:data:`HISTORY_FIELDS`), the camera
frame times and JPEG payloads, the odometry noise stream, and the message dicts (IMU, odometry,
PWM, cmd_vel, plan, static transforms). The recorder (``sim/recorder.py``), the live sensors of a
run in progress (``sim/live.py``) and the runtime's simulator driver (``runtime/sim_driver.py``)
all build their messages here, so the three agree value for value.
"""

from __future__ import annotations

import math

import numpy as np

from vinet_lightning.msgs import odometry, ros_header, yaw_quaternion
from vinet_lightning.sim.robot import Robot

__all__ = [
    "HISTORY_FIELDS",
    "START_NS",
    "cmd_vel_message",
    "encode_jpeg",
    "frame_indices",
    "imu_message",
    "odom_message",
    "odom_rng",
    "path_message",
    "pwm_message",
    "seed_for",
    "sim_time",
    "stamp_ns",
    "static_transforms",
]

START_NS = 1_700_000_000 * 10**9  # stamp of t = 0 in every simulated log (log_time == stamp)

# Columns of Rollout.history (physics rate): the state at each physics time.
HISTORY_FIELDS = ("t", "x", "y", "yaw", "v", "w", "vdot", "s_l", "s_r", "v_l", "v_r", "terrain")


def stamp_ns(t: float) -> int:
    """The log time (ns) of simulation time ``t`` (s)."""
    return START_NS + int(round(t * 1e9))  # noqa: RUF046 (numpy 1.x round() gives a float)


def sim_time(stamp: int) -> float:
    """The simulation time (s) of a log time ``stamp`` (ns)."""
    return (stamp - START_NS) * 1e-9


def seed_for(seed: int, stream: int) -> int:
    """A generator seed for one named stream of a log with this seed (independent streams)."""
    return int(np.random.SeedSequence([seed, stream]).generate_state(1)[0])


def odom_rng(seed: int) -> np.random.Generator:
    """The generator of the recorded odometry twist noise of a log with this seed."""
    return np.random.default_rng(seed_for(seed, 7))


def frame_indices(t_end: float, n_hist: int, robot: Robot) -> list[int]:
    """History rows of the camera frames of a run whose physics history ends at ``t_end``."""
    cam_dt = 1.0 / robot.camera.rate_hz
    n_frames = math.floor(t_end / cam_dt + 1e-9) + 1
    return [min(round(k * cam_dt * robot.rates.physics_hz), n_hist - 1) for k in range(n_frames)]


def encode_jpeg(rgb: np.ndarray, quality: int, index: int = 0) -> bytes:
    """The CompressedImage payload of a rendered RGB frame (as recorded)."""
    import cv2

    ok, buf = cv2.imencode(
        ".jpg", cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR), [cv2.IMWRITE_JPEG_QUALITY, quality]
    )
    if not ok:
        raise RuntimeError(f"JPEG encoding of frame {index} failed")
    return buf.tobytes()


def imu_message(t_ns: int, accel, gyro, quat, robot: Robot) -> dict:
    """``sensor_msgs/Imu`` in imu_link: one sample, covariances from the IMU's noise densities."""
    cfg = robot.imu
    av = (cfg.accel_noise_density**2) * cfg.rate_hz / 2
    gv = (cfg.gyro_noise_density**2) * cfg.rate_hz / 2
    a, g, q = accel, gyro, quat
    return {
        "header": ros_header(t_ns, "imu_link"),
        "orientation": {"x": float(q[0]), "y": float(q[1]), "z": float(q[2]), "w": float(q[3])},
        "orientation_covariance": [1e-4, 0, 0, 0, 1e-4, 0, 0, 0, 1e-3],
        "angular_velocity": {"x": float(g[0]), "y": float(g[1]), "z": float(g[2])},
        "angular_velocity_covariance": [gv, 0, 0, 0, gv, 0, 0, 0, gv],
        "linear_acceleration": {"x": float(a[0]), "y": float(a[1]), "z": float(a[2])},
        "linear_acceleration_covariance": [av, 0, 0, 0, av, 0, 0, 0, av],
    }


def odom_message(t_ns: int, hist: dict[str, np.ndarray], i: int, robot: Robot, rng) -> dict:
    """``nav_msgs/Odometry`` of history row ``i``: the true pose, the twist with the robot's
    odometry noise (drawn from ``rng``: v first, then w)."""
    n = robot.odom
    v = float(hist["v"][i] + n.v_noise * rng.standard_normal())
    w = float(hist["w"][i] + n.w_noise * rng.standard_normal())
    cov_p = [0.0] * 36
    cov_t = [0.0] * 36
    for d in range(6):
        cov_p[7 * d] = 1e-6
        cov_t[7 * d] = 1e-6
    cov_t[0], cov_t[35] = n.v_noise**2, n.w_noise**2
    x, y, yaw = float(hist["x"][i]), float(hist["y"][i]), float(hist["yaw"][i])
    return odometry(t_ns, x, y, yaw, v, w, pose_covariance=cov_p, twist_covariance=cov_t)


def pwm_message(t_ns: int, left: float, right: float) -> dict:
    """``vinet_msgs/TrackPwm``: the applied duty per track."""
    return {"header": ros_header(t_ns, "base_link"), "left": float(left), "right": float(right)}


def cmd_vel_message(v: float, w: float) -> dict:
    """``geometry_msgs/Twist``: the driver's commanded body velocity."""
    return {
        "linear": {"x": float(v), "y": 0.0, "z": 0.0},
        "angular": {"x": 0.0, "y": 0.0, "z": float(w)},
    }


def path_message(t_ns: int, plan: np.ndarray) -> dict:
    """nav_msgs/Path in odom; a (t, x, y) plan stamps each pose at START + t."""
    xy = plan[:, -2:]
    times = plan[:, 0] if plan.shape[1] >= 3 else None
    heading = np.arctan2(np.gradient(xy[:, 1]), np.gradient(xy[:, 0])) if len(xy) > 1 else [0.0]
    poses = []
    for k in range(len(xy)):
        stamp = stamp_ns(times[k]) if times is not None else t_ns
        poses.append(
            {
                "header": ros_header(stamp, "odom"),
                "pose": {
                    "position": {"x": float(xy[k, 0]), "y": float(xy[k, 1]), "z": 0.0},
                    "orientation": yaw_quaternion(float(heading[k])),
                },
            }
        )
    return {"header": ros_header(t_ns, "odom"), "poses": poses}


def static_transforms(t_ns: int, robot: Robot) -> list[dict]:
    """The /tf_static TransformStamped dicts: base_link -> camera_optical_frame and imu_link."""
    from vinet_lightning.sim.camera import CameraModel  # imports OpenCV: only when asked

    cam = CameraModel(robot)
    qx, qy, qz, qw = cam.quaternion
    cx, cy, cz = robot.camera.mount_xyz
    ix, iy, iz = robot.imu.mount_xyz
    return [
        {
            "header": ros_header(t_ns, "base_link"),
            "child_frame_id": "camera_optical_frame",
            "transform": {
                "translation": {"x": cx, "y": cy, "z": cz},
                "rotation": {"x": qx, "y": qy, "z": qz, "w": qw},
            },
        },
        {
            "header": ros_header(t_ns, "base_link"),
            "child_frame_id": "imu_link",
            "transform": {
                "translation": {"x": ix, "y": iy, "z": iz},
                "rotation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0},
            },
        },
    ]
