"""IMU (+PWM) windows at run time: the causal filter fed sample by sample, windows from a ring.

Raw IMU samples are rotated to base_link and pushed through the training pipeline's causal filter
(:class:`vinet_lightning.preprocess.resample.CausalImuStream`); its grid values go into a ring buffer
sized for one window, PWM messages into another, so a step costs the same at minute 1 and
minute 60. A window ending at ``t`` is read with the pipeline's own interpolation and hold
(``interp_grid``, ``hold``, ``window_times``): the same numbers as ``process_log`` with
``pairing.mode: same_time``, once the IMU has arrived past ``t``.
"""

from __future__ import annotations

import math

import numpy as np

from vinet_lightning.preprocess.resample import CausalImuStream, hold, interp_grid, window_times
from vinet_lightning.preprocess.samples import rotate_imu
from vinet_lightning.preprocess.settings import PrepConfig
from vinet_lightning.runtime.ring import Ring

__all__ = ["ImuWindows"]

_PWM_KEEP = 512  # PWM messages kept (the one in force at a window's start is among them)


class ImuWindows:
    """Push IMU and PWM as they arrive; :meth:`window` gives the (D, 6+k) float32 window or why
    not. ``r_bi`` rotates the IMU to base_link (None: sensor axes); ``pwm_fields`` = k."""

    def __init__(
        self, cfg: PrepConfig, r_bi: np.ndarray | None, pwm_fields: int = 2, lag_s: float = 1.0
    ) -> None:
        """``lag_s``: how far behind the newest IMU sample a window may end (a frame waiting for
        odometry, IMU arriving in batches): the ring holds one window plus this."""
        if cfg.imu_filter != "causal":
            raise ValueError("the runtime needs imu_filter: causal (zero_phase needs the future)")
        self.cfg = cfg
        self.r_bi = r_bi if cfg.rotate_imu_to_base else None
        self.k = pwm_fields
        self._span_s = (cfg.window - 1) / cfg.imu_rate_hz + lag_s
        self.stream = CausalImuStream(
            cfg.imu_rate_hz,
            cfg.max_imu_gap_s,
            cfg.filter_order,
            cfg.cutoff_ratio,
            keep_finished=False,
            emit=self._emit,
        )
        self.grid: Ring | None = None
        self.pwm = Ring(_PWM_KEEP, 1 + pwm_fields)
        self.t_imu = -math.inf  # newest raw IMU time

    def _emit(self, stream: CausalImuStream, start: int, vals: np.ndarray) -> None:
        if start == 0:  # a new gap-free stretch: a ring for one window at its native period
            cap = math.ceil(self._span_s / stream.dt) + 8
            if self.grid is None or self.grid.capacity != cap:
                self.grid = Ring(cap, vals.shape[1])
            self.grid.clear()
        self.grid.extend(vals)

    def push_imu(self, t: np.ndarray, accel_gyro: np.ndarray) -> None:
        """Raw IMU samples: times (N,) s, (N, 6) ax ay az wx wy wz in the IMU's frame."""
        t = np.asarray(t, dtype=np.float64).reshape(-1)
        if not len(t):
            return
        vals = np.asarray(accel_gyro, dtype=np.float64).reshape(-1, 6)
        if self.r_bi is not None:
            vals = rotate_imu(vals, self.r_bi)
        keep = t > self.t_imu  # out-of-order or repeated samples: dropped, as the cache does
        self.stream.push(t[keep], vals[keep])
        self.t_imu = max(self.t_imu, float(t[-1]))

    def push_pwm(self, t: float, values) -> None:
        """One PWM command (k values) in force from ``t``."""
        self.pwm.append(np.concatenate([[t], np.asarray(values, dtype=np.float64).reshape(-1)]))

    def covers(self, t_end: float) -> bool:
        """Whether the filtered IMU has reached past ``t_end`` (a window ending there is final)."""
        s = self.stream
        if not s.ready or s.n < 2:
            return False
        return math.floor((t_end - s.t0) / s.dt) <= s.n - 2

    def window(self, t_end: float) -> np.ndarray | str:
        """The window ending at ``t_end`` (D, 6+k) float32, or the reason there is none:
        ``imu_pending`` (not covered yet), ``imu_gap`` (it spans a gap or the IMU's start),
        ``no_pwm`` (no PWM command before its start)."""
        if not self.covers(t_end):
            return "imu_pending"
        s = self.stream
        times = window_times(
            np.array([t_end], dtype=np.float64),
            self.cfg.window,
            self.cfg.imu_rate_hz,
            centred=False,
        )
        if times[0, 0] < s.t0 or math.floor((times[0, 0] - s.t0) / s.dt) < self.grid.base:
            return "imu_gap"
        win = interp_grid(self.grid.view(), self.grid.base, s.t0, s.dt, s.n, times)
        p = self.pwm.view()
        if self.k:
            pw, ok = hold(p[:, 0], p[:, 1:], times)
            if not ok[0]:
                return "no_pwm"
            win = np.concatenate([win[0], pw[0]], axis=1)
        else:
            win = win[0]
        return win.astype(np.float32)
