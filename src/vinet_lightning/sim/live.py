"""Sensor messages while a run is in progress, for a classifier in the loop.

``Simulator.run`` hands a :class:`LiveSensors` to a driver that sets ``wants_sensors``. It reads the
physics history as it grows and gives the messages ``record`` writes for the same run, value for
value: camera frames (the same JPEG bytes), IMU samples, odometry (with the same twist noise) and
the applied PWM. It draws from copies of the simulator's sensor generators, so the run and what
is recorded afterwards are the same with and without it.

An IMU sample needs the next physics state for its rates of change, so at control time ``t`` the
newest final IMU sample is one IMU period old; :meth:`LiveSensors.ready_s` gives that time and
every stream is served up to a given time.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass

import numpy as np

from vinet_lightning.sim.imu import ImuNoise, ImuStream, imu_times, make_profiles
from vinet_lightning.sim.sensors import (
    HISTORY_FIELDS,
    START_NS,
    encode_jpeg,
    frame_indices,
    odom_message,
    odom_rng,
    sim_time,
    stamp_ns,
    static_transforms,
)

__all__ = ["LiveFrame", "LiveSensors"]


@dataclass(frozen=True)
class LiveFrame:
    """One camera frame as recorded: stamp (ns since the log epoch), JPEG payload."""

    stamp_ns: int
    jpeg: bytes

    @property
    def t(self) -> float:
        """Simulation time (s)."""
        return sim_time(self.stamp_ns)


def _stamps(times) -> np.ndarray:
    """:func:`stamp_ns` of each time, as an int64 array."""
    return np.array([stamp_ns(t) for t in times], dtype=np.int64)


class _Rows:
    """The rows of one stream so far, as arrays that share one count and grow at the end.

    Each array is ``(width, dtype)`` (width 0: one value a row); the capacity doubles when full,
    so adding m rows costs O(m) amortised, not a copy of every row held. Rows once added never
    change, so the views :meth:`upto` gave stay valid after the arrays grow.
    """

    def __init__(self, *arrays: tuple[int, type], capacity: int = 64) -> None:
        self._arrays = [np.zeros((capacity, w) if w else capacity, dtype) for w, dtype in arrays]
        self._n = 0

    def __len__(self) -> int:
        return self._n

    def add(self, *columns) -> None:
        """Append rows: one array-like per array, each with the same number of rows."""
        n, m = self._n, self._n + len(columns[0])
        if m > len(self._arrays[0]):
            cap = max(m, 2 * len(self._arrays[0]))
            for j, a in enumerate(self._arrays):
                grown = np.zeros((cap, *a.shape[1:]), a.dtype)
                grown[:n] = a[:n]
                self._arrays[j] = grown
        for a, c in zip(self._arrays, columns):
            a[n:m] = c
        self._n = m

    def upto(self, k: int | None = None) -> list[np.ndarray]:
        """Views of the first ``k`` rows (all rows if None) of each array."""
        k = self._n if k is None else k
        return [a[:k] for a in self._arrays]


class LiveSensors:
    """The sensor messages of the run so far (see module docstring); arrays, times as stamps."""

    def __init__(self, sim, n_steps: int, history: list, rows: list) -> None:
        self.sim, self.robot, self.world = sim, sim.robot, sim.world
        self._hist, self._rows = history, rows
        rates = self.robot.rates
        self._dt = 1.0 / rates.physics_hz
        t_end = n_steps * self._dt
        self._rngs = {k: copy.deepcopy(v) for k, v in sim.rngs.items()}
        self._noise = ImuNoise.draw(
            len(imu_times(t_end, self.robot.imu.rate_hz)), self._rngs["imu"]
        )
        self._profiles = None
        self._renderer = None
        self._frames: list[LiveFrame] = []
        self._odom_rng = odom_rng(sim.seed)
        self._odom_every = max(1, round(rates.physics_hz / rates.odom_hz))
        # everything grows by the new rows of each tick only (a run calls these at every tick)
        self._hist_rows = _Rows((len(HISTORY_FIELDS), float), capacity=n_steps + 2)
        self._imu = None  # sim.imu.ImuStream, made on the first call
        self._imu_n_hist = 0  # history rows the IMU stream has seen
        # t (s) to search, stamp (ns), accel, gyro
        self._imu_rows = _Rows((0, float), (0, np.int64), (3, float), (3, float))
        # stamp (ns); x, y, qx, qy, qz, qw (orientation), v, w (noisy twist)
        self._odom_rows = _Rows((0, np.int64), (8, float))
        # t (s) to search, stamp (ns), duties (float32 values, as the message carries them)
        self._pwm_rows = _Rows((0, float), (0, np.int64), (2, float))

    # ---- static sensor description -------------------------------------------------------
    def camera_info(self) -> dict:
        """The /camera/camera_info fields (no header), as recorded."""
        from vinet_lightning.sim.camera import CameraModel

        return CameraModel(self.robot).camera_info()

    def static_transforms(self) -> list[dict]:
        """The /tf_static TransformStamped dicts (base_link -> camera_optical_frame, imu_link)."""
        return static_transforms(START_NS, self.robot)

    # ---- time ----------------------------------------------------------------------------
    def now_s(self) -> float:
        """Time of the newest physics state."""
        return self._hist[-1][0] if self._hist else 0.0

    def ready_s(self) -> float:
        """Time up to which every stream is final (the newest final IMU sample); -1 before any."""

        if not self._hist:
            return -1.0
        t = imu_times(self.now_s(), self.robot.imu.rate_hz)
        return float(t[-2]) if len(t) >= 2 else -1.0

    def _history(self) -> dict[str, np.ndarray]:
        """The physics history so far as columns (views of one array grown by the new rows)."""
        rows, n = self._hist_rows, len(self._hist)
        if n > len(rows):
            rows.add(np.asarray(self._hist[len(rows) : n], dtype=float))
        (arr,) = rows.upto(n)
        return {k: arr[:, i] for i, k in enumerate(HISTORY_FIELDS)}

    # ---- streams -------------------------------------------------------------------------
    def imu(self, until_s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """IMU up to ``until_s`` (<= ready_s()): stamps (N,) int64 ns, accel (N, 3), gyro (N, 3)
        in imu_link, equal to the recorded /imu/data."""

        if self._imu is None:
            self._profiles = make_profiles(self.world, self.robot, self._rngs["profile"])
            self._imu = ImuStream(self.world, self.robot, self._profiles, self._noise)
        if len(self._hist) > self._imu_n_hist:
            self._imu_n_hist = len(self._hist)
            d = self._imu.advance(self._history())  # the samples that became final
            if len(d.t):
                self._imu_rows.add(d.t, _stamps(d.t), d.accel, d.gyro)
        rows = self._imu_rows
        t = rows.upto()[0]
        k = int(np.searchsorted(t, min(until_s, self.ready_s()) + 1e-9, side="right"))
        _, ns, acc, gyr = rows.upto(k)
        return ns, acc, gyr

    def odom(self, until_s: float) -> tuple[np.ndarray, np.ndarray]:
        """Odometry (/odom) up to ``until_s``: stamps (N,) int64 ns and (N, 8) float64 columns
        x, y, qx, qy, qz, qw (orientation), v, w (twist with the recorded noise)."""
        rows, n_hist = self._odom_rows, len(self._hist)
        start = len(rows) * self._odom_every
        if start < n_hist:
            hist = self._history()
            idx = range(start, n_hist, self._odom_every)
            ns, vals = _stamps(hist["t"][i] for i in idx), []
            for t_ns, i in zip(ns, idx):
                m = odom_message(int(t_ns), hist, i, self.robot, self._odom_rng)
                p, tw = m["pose"]["pose"], m["twist"]["twist"]
                pos, q, v, w = p["position"], p["orientation"], tw["linear"], tw["angular"]
                vals.append((pos["x"], pos["y"], q["x"], q["y"], q["z"], q["w"], v["x"], w["z"]))
            rows.add(ns, np.array(vals, dtype=np.float64))
        ns = rows.upto()[0]
        k = int(np.searchsorted(ns, stamp_ns(until_s), side="right"))
        return tuple(rows.upto(k))

    def pwm(self, until_s: float) -> tuple[np.ndarray, np.ndarray]:
        """Applied PWM (/cmd_pwm) up to ``until_s``: stamps (N,) int64 ns, duties (N, 2) as the
        message carries them (vinet_msgs/TrackPwm: float32)."""
        rows = self._pwm_rows
        if len(self._rows) > len(rows):  # rows are appended in time order
            new = self._rows[len(rows) :]
            t = np.array([r[0] for r in new], dtype=float)
            duty = np.array([(r[6], r[7]) for r in new], dtype=np.float32).reshape(-1, 2)
            rows.add(t, _stamps(t), duty)
        t = rows.upto()[0]
        k = int(np.searchsorted(t, until_s + 1e-12, side="right"))
        _, ns, duty = rows.upto(k)
        return ns, duty

    def frames(self, until_s: float) -> list[LiveFrame]:
        """Every camera frame up to ``until_s``, rendered in order (the recorded JPEG bytes)."""
        if not self._hist:
            return []
        now = self.now_s()
        idx = frame_indices(min(until_s, now), len(self._hist), self.robot)
        if len(idx) > len(self._frames):
            if self._renderer is None:
                from vinet_lightning.sim.camera import GroundRenderer

                r = self._rngs
                self._renderer = GroundRenderer(
                    self.world, self.robot, r["texture"], r["lighting"], r["camera"]
                )
            hist = self._history()
            q = self.robot.camera.jpeg_quality
            for k in range(len(self._frames), len(idx)):
                h = idx[k]
                rgb = self._renderer.render(
                    hist["t"][h], hist["x"][h], hist["y"][h], hist["yaw"][h], hist["v"][h]
                )
                self._frames.append(LiveFrame(stamp_ns(hist["t"][h]), encode_jpeg(rgb, q, k)))
        return list(self._frames)
