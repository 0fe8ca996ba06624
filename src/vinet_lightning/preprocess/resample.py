"""IMU at any native rate → windows at ``imu_rate_hz``: gap split, anti-aliasing, interpolation.

Each gap-free stretch of IMU samples is put on a uniform grid at its native rate, low-passed with
a Butterworth filter below the target Nyquist frequency, and then sampled at the window times.
Two filters (``imu_filter`` in the data settings):

- ``causal`` (default): ``scipy.signal.sosfilt`` run forward only, with its state carried, so
  every filtered value depends on the past alone. :class:`CausalImuStream` does it sample batch by
  sample batch; the training pipeline runs the same class over the whole log in one batch, so the
  robot (which never has the future) gets bit-identical windows on the same log. The native
  period of a stretch is the median of its first ``DT_INTERVALS`` intervals (known once they
  arrived), not of the whole stretch.
- ``zero_phase``: ``sosfiltfilt`` (forward and backward; no phase lag but about 0.5 s of data
  after each time), for offline analysis only: no robot can compute it.

A window that does not lie inside one stretch (it spans a gap longer than ``max_gap_s`` or the
log's edge) is reported invalid, never filled in. PWM is held (zero-order) to the window times: a
command is in force until the next one.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import signal

__all__ = [
    "DT_INTERVALS",
    "IMU_FILTERS",
    "CausalImuStream",
    "ImuResampler",
    "hold",
    "interp_grid",
    "window_times",
]

IMU_FILTERS = ("causal", "zero_phase")
DT_INTERVALS = 8  # causal: a stretch's native period is the median of its first 8 intervals


@dataclass
class _Segment:
    t0: float
    dt: float
    values: np.ndarray  # (n, C), filtered, on the uniform grid t0 + k * dt

    @property
    def t1(self) -> float:
        return self.t0 + (len(self.values) - 1) * self.dt


def _lowpass(native_hz: float, rate_hz: float, order: int, cutoff_ratio: float):
    """The anti-aliasing Butterworth (second-order sections), or None when not downsampling."""
    cutoff = cutoff_ratio * rate_hz / 2
    if native_hz > 2 * cutoff * 1.05:  # only downsampling can alias
        return signal.butter(order, cutoff, btype="low", fs=native_hz, output="sos")
    return None


def interp_grid(
    values: np.ndarray, base: int, t0: float, dt: float, n: int, times: np.ndarray
) -> np.ndarray:
    """Linear interpolation of a segment's grid values at ``times`` (M, D) → (M, D, C) float32.

    ``values`` holds the grid rows ``base .. base + len(values) - 1`` of a segment of ``n`` rows
    starting at ``t0`` with step ``dt`` (a ring buffer's view; the whole segment: base 0). The
    arithmetic is the same whatever ``base``, so a window read from the robot's ring buffer equals
    the training pipeline's bit for bit."""
    pos = (times - t0) / dt
    i0 = np.clip(np.floor(pos).astype(np.int64), 0, n - 2)
    frac = (pos - i0)[..., None]
    j = i0 - base
    return (values[j] * (1 - frac) + values[j + 1] * frac).astype(np.float32)


class CausalImuStream:
    """The causal filter, incrementally: ``push`` raw samples in time order, read filtered grid
    values of the current stretch (``segment``) and of finished ones (``finished``).

    Chunking does not change the result: ``push`` of a whole log and ``push`` sample by sample
    give the same values bit for bit (tested), the property the robot's runtime relies on.
    ``keep_finished=False`` (the robot) drops finished stretches; ``emit`` (when given) is called
    with each batch of new grid values ``(segment, start_index, values)`` instead of keeping them
    (the runtime's ring buffer keeps the recent ones)."""

    def __init__(
        self,
        rate_hz: float,
        max_gap_s: float,
        order: int = 4,
        cutoff_ratio: float = 0.8,
        keep_finished: bool = True,
        emit=None,
    ) -> None:
        self.rate_hz, self.max_gap_s = rate_hz, max_gap_s
        self.order, self.cutoff_ratio = order, cutoff_ratio
        self.keep_finished = keep_finished
        self.emit = emit
        self.finished: list[_Segment] = []
        self.n_gaps = 0
        self.n_segments = 0  # stretches started (their ids: 1, 2, ...)
        self._t_last: float | None = None
        self._pending_t: list[np.ndarray] = []  # raw samples before the period is known
        self._pending_v: list[np.ndarray] = []
        self._prev_t = np.empty(0)  # the last raw sample of the stretch (interpolation bracket)
        self._prev_v = np.empty((0, 0))
        self.t0 = self.dt = 0.0
        self.n = 0  # grid rows of the current stretch so far
        self.ready = False  # period known, grid values flowing
        self._sos = None
        self._zi = None
        self._chunks: list[np.ndarray] = []

    # -- input -----------------------------------------------------------------------------
    def push(self, t: np.ndarray, values: np.ndarray) -> None:
        """Raw samples ``t`` (N,) increasing seconds (after the previous push), ``values`` (N, C)."""
        t = np.asarray(t, dtype=np.float64)
        values = np.asarray(values, dtype=np.float64)
        if len(t) == 0:
            return
        prev = np.array([self._t_last]) if self._t_last is not None else np.empty(0)
        gaps = np.flatnonzero(np.diff(np.concatenate([prev, t])) > self.max_gap_s)
        if len(prev):
            breaks = gaps  # index into t of the first sample after each gap
        else:
            breaks = gaps + 1
            self._start_segment()
        start = 0
        for b in breaks:
            if b > start:
                self._extend(t[start:b], values[start:b])
            self.n_gaps += 1
            self._finish_segment()
            self._start_segment()
            start = int(b)
        self._extend(t[start:], values[start:])
        self._t_last = float(t[-1])

    def close(self) -> None:
        """End of the data: the current stretch is finished."""
        if self._t_last is not None:
            self._finish_segment()
            self._t_last = None

    # -- output ----------------------------------------------------------------------------
    def segment(self) -> _Segment | None:
        """The current stretch's grid values so far (``keep_finished`` streams keep them)."""
        if not self.ready or not self._chunks:
            return None
        if len(self._chunks) > 1:
            self._chunks = [np.concatenate(self._chunks)]
        return _Segment(self.t0, self.dt, self._chunks[0])

    @property
    def t1(self) -> float:
        """Time of the newest grid value of the current stretch (-inf before any)."""
        return self.t0 + (self.n - 1) * self.dt if self.ready and self.n else -np.inf

    # -- internals -------------------------------------------------------------------------
    def _start_segment(self) -> None:
        self.n_segments += 1
        self._pending_t, self._pending_v = [], []
        self._prev_t, self._prev_v = np.empty(0), np.empty((0, 0))
        self.ready, self.n, self._sos, self._zi, self._chunks = False, 0, None, None, []

    def _finish_segment(self) -> None:
        seg = self.segment()
        if seg is not None and len(seg.values) >= 2 and self.keep_finished:
            self.finished.append(seg)
        self.ready, self._chunks = False, []

    def _extend(self, t: np.ndarray, v: np.ndarray) -> None:
        if len(t) == 0:
            return
        if not self.ready:
            self._pending_t.append(t)
            self._pending_v.append(v)
            pt = np.concatenate(self._pending_t)
            if len(pt) < DT_INTERVALS + 1:
                return
            pv = np.concatenate(self._pending_v)
            self.t0 = float(pt[0])
            self.dt = float(np.median(np.diff(pt[: DT_INTERVALS + 1])))
            self._sos = _lowpass(1.0 / self.dt, self.rate_hz, self.order, self.cutoff_ratio)
            self.ready = True
            self._pending_t, self._pending_v = [], []
            t, v, self._prev_t, self._prev_v = pt, pv, np.empty(0), np.empty((0, pv.shape[1]))
        xt = np.concatenate([self._prev_t, t])
        xv = np.concatenate([self._prev_v, v]) if len(self._prev_t) else v
        # grid rows self.n .. while t0 + k dt <= the newest raw time (their bracket has arrived)
        k_end = int(np.floor((xt[-1] - self.t0) / self.dt)) + 1
        k = np.arange(self.n, k_end + 1)
        grid = self.t0 + self.dt * k
        k, grid = k[grid <= xt[-1]], grid[grid <= xt[-1]]
        self._prev_t, self._prev_v = xt[-1:], xv[-1:]
        if len(k) == 0:
            return
        vals = np.stack([np.interp(grid, xt, xv[:, c]) for c in range(xv.shape[1])], 1)
        if self._sos is not None:
            if self._zi is None:  # start in steady state at the first value: no start-up step
                self._zi = signal.sosfilt_zi(self._sos)[:, :, None] * vals[0][None, None, :]
            vals, self._zi = signal.sosfilt(self._sos, vals, axis=0, zi=self._zi)
        start = self.n
        self.n += len(vals)
        if self.emit is not None:
            self.emit(self, start, vals)
        if self.keep_finished:
            self._chunks.append(vals)


class ImuResampler:
    """Filtered, gap-aware IMU that can be sampled at arbitrary window times."""

    def __init__(
        self,
        t: np.ndarray,
        values: np.ndarray,
        rate_hz: float,
        max_gap_s: float,
        order: int = 4,
        cutoff_ratio: float = 0.8,
        imu_filter: str = "causal",
    ) -> None:
        """``t`` (N,) increasing seconds, ``values`` (N, C); cutoff = cutoff_ratio · rate_hz / 2;
        ``imu_filter``: ``causal`` or ``zero_phase`` (module docstring)."""
        if imu_filter not in IMU_FILTERS:
            raise ValueError(f"imu_filter {imu_filter!r}: not one of {', '.join(IMU_FILTERS)}")
        self.rate_hz = rate_hz
        self.segments: list[_Segment] = []
        self.n_gaps = 0
        if len(t) < 2:
            self._starts = np.empty(0)
            return
        if imu_filter == "causal":
            stream = CausalImuStream(rate_hz, max_gap_s, order, cutoff_ratio)
            stream.push(t, values)
            stream.close()
            self.segments, self.n_gaps = stream.finished, stream.n_gaps
            self._starts = np.array([s.t0 for s in self.segments])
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
            sos = _lowpass(1.0 / dt, rate_hz, order, cutoff_ratio)
            if sos is not None:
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
            out[rows] = interp_grid(seg.values, 0, seg.t0, seg.dt, len(seg.values), times[rows])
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
