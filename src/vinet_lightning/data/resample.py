"""IMU at any native rate → windows at ``imu_rate_hz``: gap split, anti-aliasing, interpolation.

Each gap-free stretch of IMU samples is put on a uniform grid at its native rate, low-passed with
a zero-phase Butterworth filter (``scipy.signal.sosfiltfilt``) below the target Nyquist frequency,
and then sampled at the window times. A window that does not lie inside one stretch (it spans a
gap longer than ``max_gap_s`` or the log's edge) is reported invalid, never filled in.
PWM is held (zero-order) to the window times: a command is in force until the next one.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import signal

__all__ = ["ImuResampler", "hold", "window_times"]


@dataclass
class _Segment:
    t0: float
    dt: float
    values: np.ndarray  # (n, C), filtered, on the uniform grid t0 + k * dt

    @property
    def t1(self) -> float:
        return self.t0 + (len(self.values) - 1) * self.dt


class ImuResampler:
    """Filtered, gap-aware IMU that can be sampled at arbitrary window times."""

    def __init__(
        self, t: np.ndarray, values: np.ndarray, rate_hz: float, max_gap_s: float,
        order: int = 4, cutoff_ratio: float = 0.8,
    ) -> None:  # fmt: skip
        """``t`` (N,) increasing seconds, ``values`` (N, C); cutoff = cutoff_ratio · rate_hz / 2."""
        self.rate_hz = rate_hz
        self.segments: list[_Segment] = []
        self.n_gaps = 0
        if len(t) < 2:
            return
        breaks = np.flatnonzero(np.diff(t) > max_gap_s) + 1
        self.n_gaps = len(breaks)
        for seg_t, seg_v in zip(np.split(t, breaks), np.split(values, breaks)):
            if len(seg_t) < 2:
                continue
            dt = float(np.median(np.diff(seg_t)))
            n = int(np.floor((seg_t[-1] - seg_t[0]) / dt)) + 1
            grid = seg_t[0] + dt * np.arange(n)
            vals = np.stack([np.interp(grid, seg_t, seg_v[:, c]) for c in range(seg_v.shape[1])], 1)
            native = 1.0 / dt
            cutoff = cutoff_ratio * rate_hz / 2
            if native > 2 * cutoff * 1.05:  # only downsampling can alias
                sos = signal.butter(order, cutoff, btype="low", fs=native, output="sos")
                padlen = min(3 * (2 * len(sos) + 1), n - 1)
                if n <= 3 * order:  # too short for a meaningful zero-phase filter
                    continue
                vals = signal.sosfiltfilt(sos, vals, axis=0, padlen=padlen)
            self.segments.append(_Segment(float(seg_t[0]), dt, vals))
        self._starts = np.array([s.t0 for s in self.segments])

    def sample(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Values at ``times`` (M, D) → (M, D, C) float32 and a (M,) mask of complete windows."""
        m, d = times.shape
        c = self.segments[0].values.shape[1] if self.segments else 6
        out = np.full((m, d, c), np.nan, dtype=np.float32)
        valid = np.zeros(m, dtype=bool)
        if not self.segments:
            return out, valid
        seg_idx = np.searchsorted(self._starts, times[:, 0], side="right") - 1
        for s_i in np.unique(seg_idx[seg_idx >= 0]):
            seg = self.segments[s_i]
            rows = np.flatnonzero((seg_idx == s_i) & (times[:, -1] <= seg.t1 + 1e-9))
            if len(rows) == 0:
                continue
            pos = (times[rows] - seg.t0) / seg.dt
            i0 = np.clip(np.floor(pos).astype(np.int64), 0, len(seg.values) - 2)
            frac = (pos - i0)[..., None]
            out[rows] = (seg.values[i0] * (1 - frac) + seg.values[i0 + 1] * frac).astype(np.float32)
            valid[rows] = True
        return out, valid


def window_times(anchor: np.ndarray, window: int, rate_hz: float, centred: bool) -> np.ndarray:
    """(M, D) sample times of windows centred on ``anchor`` or ending at it (run-time pairing)."""
    k = np.arange(window, dtype=np.float64)
    offs = (k - (window - 1) / 2) / rate_hz if centred else (k - (window - 1)) / rate_hz
    return anchor[:, None] + offs[None, :]


def hold(t_msg: np.ndarray, values: np.ndarray, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Zero-order hold of messages (t_msg, values (N, C)) at ``times`` (M, D) → (M, D, C), valid
    where a message precedes every sample time."""
    m, d = times.shape
    c = values.shape[1] if values.ndim == 2 else 1
    if len(t_msg) == 0:
        return np.full((m, d, c), np.nan, dtype=np.float32), np.zeros(m, dtype=bool)
    i = np.searchsorted(t_msg, times, side="right") - 1
    out = values[np.clip(i, 0, None)].astype(np.float32)
    return out, (i >= 0).all(axis=1)
