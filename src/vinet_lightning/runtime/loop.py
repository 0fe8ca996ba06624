"""The on-robot loop: sensors in, one narrow ``step`` per control period, commands out.

Per control step (the bundle's rate, 20 Hz for T_s = 0.05 s): the newest camera frame whose
odometry and IMU have arrived past its time → its patch along the expected trajectory and the IMU
(+PWM) window ending at it (the training pipeline's own functions, ``same_time`` pairing) →
perception (the bundle's spec on the chosen backend: TorchScript by default,
ONNX Runtime or torch.export; batch 1) → navigation class → scheduler (debounced, fallback) → that
terrain's NMPC (eq. (4)) → u → its GP → PWM.

Faults never raise (each is an event, counted and logged):

- camera or IMU stale (nothing new for ``sensor_timeout_s``): the last class is held; after
  ``fallback_after_s`` the scheduler's conservative controller drives the reference at
  ``fallback_speed``; after ``stop_after_s`` a safe stop (decelerate within the Δu bounds) until
  both sensors are back;
- the model returns NaN/inf: a missing prediction (the scheduler's own timeout then applies);
- the NMPC fails or overruns its budget: the shifted previous plan, then a safe stop
  (:class:`vinet_lightning.control.nmpc.NMPC`);
- a whole step longer than its budget: ``step_overrun``.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from vinet_lightning.control.scheduler import Scheduler
from vinet_lightning.preprocess.geometry import Camera
from vinet_lightning.preprocess.samples import frame_patch, frame_pose
from vinet_lightning.runtime.events import EventLog
from vinet_lightning.runtime.imu_window import ImuWindows
from vinet_lightning.runtime.latency import Latency
from vinet_lightning.runtime.perception import Perception, Prediction, bundle_perception
from vinet_lightning.runtime.ring import Ring
from vinet_lightning.runtime.robot_bundle import RobotBundle
from vinet_lightning.runtime.settings import RuntimeSettings

__all__ = ["MODES", "FrameJob", "Reference", "RuntimeLoop", "Sample", "StepOutput"]

#: degraded modes, mildest first
MODES = ("normal", "hold", "fallback", "stop")
_ODOM_KEEP = 512  # odometry rows kept (a few seconds at any usual rate)


class Reference(Protocol):
    """What the loop tracks: states (M, 3) x, y, θ and inputs (M, 2) v, ω at times (M,)."""

    def states(self, times: np.ndarray) -> np.ndarray: ...
    def inputs(self, times: np.ndarray) -> np.ndarray: ...


@dataclass(frozen=True)
class Sample:
    """The network's inputs for one frame, as built at run time (for tests and logs)."""

    t: float
    patch: np.ndarray  # (3, P, P) uint8
    imu: np.ndarray  # (D, C) float32


@dataclass
class StepOutput:
    """One control step's decision."""

    t: float
    mode: str
    active: str
    u: np.ndarray  # (2,) v, ω
    pwm: tuple[float, float]
    status: str  # NMPC status: ok, shifted, safe_stop (or ``stopped`` in the stop mode)
    plan: np.ndarray | None  # (N, 3) planned states
    prediction: Prediction | None  # a new prediction this step


@dataclass
class _Frame:
    t: float
    msg: Any
    img_type: str
    cam: Camera


@dataclass(frozen=True)
class FrameJob:
    """A frame ready for perception: its IMU window and pose at its time."""

    frame: _Frame
    window: np.ndarray
    pose: tuple


class RuntimeLoop:
    """Feed ``on_imu``/``on_odom``/``on_pwm``/``on_frame`` as messages arrive; call ``step``."""

    def __init__(
        self,
        rb: RobotBundle,
        settings: RuntimeSettings,
        r_bi: np.ndarray | None = None,
        perception: Perception | None = None,
        keep_samples: bool = False,
    ) -> None:
        self.rb, self.settings = rb, settings
        self.cfg = rb.prep
        if perception is None:  # the manifest's spec on settings.backend, warmed up
            perception = bundle_perception(rb, settings.backend, settings.threads)
        self.perception = perception
        # a frame waits at most sensor_timeout_s: the IMU ring keeps a window plus that lag
        self.imu = ImuWindows(rb.prep, r_bi, rb.pwm_fields, lag_s=settings.sensor_timeout_s + 0.5)
        self.odom = Ring(_ODOM_KEEP, 6)
        self.events = EventLog()
        self.latency = Latency()
        self.scheduler = Scheduler(list(rb.controllers), rb.scheduler)
        self.controllers = rb.controllers
        self.active = self.scheduler.active
        first = next(iter(rb.controllers.values())).nmpc.settings
        self.ts, self.horizon = first.ts, first.horizon
        self.budget = settings.step_budget_s or 1.0 / rb.control_hz
        self.mode = "normal"
        self.samples: list[Sample] | None = [] if keep_samples else None
        self.on_prediction: Callable[[Prediction], None] | None = None
        #: a perception thread (``submit(job)``, ``take()`` the newest result or None), if any
        self.worker: Any = None
        self._pending: _Frame | None = None
        self._t_frame = -math.inf  # arrival of the newest frame
        self._t_start: float | None = None
        self._tau: float | None = None  # reference progress time
        self._u = np.zeros(2)
        self._last_step: float | None = None
        self._stale: set[str] = set()
        for c in rb.controllers.values():
            c.nmpc.reset()

    # -- inputs ----------------------------------------------------------------------------
    def on_imu(self, t: np.ndarray, accel_gyro: np.ndarray) -> None:
        """IMU samples (N,) s, (N, 6) in the IMU's frame; NaN/inf rows are dropped (counted):
        one would poison the causal filter's state."""
        t = np.atleast_1d(np.asarray(t, dtype=np.float64))
        v = np.asarray(accel_gyro, dtype=np.float64).reshape(-1, 6)
        ok = np.isfinite(v).all(axis=1) & np.isfinite(t)
        if not ok.all():
            self.events.add(float(t[~ok][0]), "imu_nan", f"{int((~ok).sum())} sample(s) dropped")
            t, v = t[ok], v[ok]
        self.imu.push_imu(t, v)

    def on_odom(self, t: float, x: float, y: float, yaw: float, v: float, w: float) -> None:
        """One odometry message: pose and twist in base_link."""
        last = self.odom.last()
        if last is None or t > last[0]:
            self.odom.append(np.array([t, x, y, yaw, v, w], dtype=np.float64))

    def on_pwm(self, t: float, values) -> None:
        """The actuation in force from ``t`` (what the motors were sent; the model's input)."""
        self.imu.push_pwm(t, values)

    def on_frame(self, t: float, msg: Any, img_type: str, cam: Camera) -> None:
        """A camera frame (not decoded yet); the newest replaces one still waiting."""
        if self._pending is not None:
            self.events.count("frames_skipped")
        self._pending = _Frame(float(t), msg, img_type, cam)
        self._t_frame = max(self._t_frame, float(t))

    # -- the step --------------------------------------------------------------------------
    def step(
        self, t: float, x0: np.ndarray, reference: Reference, t_ref: float | None = None
    ) -> StepOutput:
        """One control step at time ``t`` from pose ``x0`` = (x, y, θ).

        The reference is read from its progress time: by default the loop's own, which advances
        at the reduced speed while degraded and stands still while stopped (the robot falls
        behind the schedule with it); ``t_ref`` overrides it (a replay: the recorded pose is at
        the recorded time, whatever the loop decided)."""
        lat = self.latency
        t_step = lat.start()
        if self._t_start is None:
            self._t_start = self._tau = t
        n_perceived = len(lat.samples.get("perception", ()))
        pred = self._perceive(t)
        t1 = lat.start()
        self._update_mode(t)
        prev = self.active
        if self.mode == "normal":
            # no (finite) prediction this step: None, and the scheduler still sees time pass
            nav = self.rb.navigation.get(pred.terrain) if pred and pred.terrain else None
            self.active = self.scheduler.update(t, nav)
        elif self.mode in ("fallback", "stop"):
            self.active = self.rb.scheduler.fallback
        if self.active != prev:
            self.controllers[self.active].nmpc.handover_from(self.controllers[prev].nmpc)
            self.events.add(t, "switch", f"{prev} -> {self.active} ({self.mode})")
        t2 = lat.since("scheduler", t1)
        speed = {"normal": 1.0, "hold": 1.0, "fallback": self.settings.fallback_speed}.get(
            self.mode, 0.0
        )
        dt = 0.0 if self._last_step is None else t - self._last_step
        self._last_step = t
        self._tau = self._tau + speed * dt if t_ref is None else t_ref
        ctl = self.controllers[self.active]
        plan = None
        if self.mode == "stop":
            s = ctl.nmpc.settings
            step = np.asarray(s.du_max) * s.ts
            self._u = self._u - np.clip(self._u, -step, step)
            status, t3 = "stopped", lat.start()
            ctl.nmpc.reset(self._u)  # no stale warm start when driving resumes
        else:
            tt = self._tau + speed * self.ts * np.arange(1, self.horizon + 1)
            x_ref = reference.states(tt)
            u_ref = reference.inputs(tt) * speed
            fell_back = ctl.nmpc.faults.compiled_fallback
            res = ctl.nmpc.step(np.asarray(x0, dtype=float), x_ref, u_ref)
            t3 = lat.since("nmpc", t2)
            if ctl.nmpc.faults.compiled_fallback > fell_back:  # solved, by the portable solver
                self.events.count("nmpc_compiled_fallback")
            if res.fault:
                self.events.add(t, f"nmpc_{res.fault}", f"{self.active}: {res.status}")
            if res.status != "ok":
                self.events.count(f"nmpc_{res.status}")
            self._u, status = res.u.copy(), res.status
            if res.plan is not None:
                plan = _rollout(np.asarray(x0, dtype=float), res.plan, self.ts)
        if status in ("stopped", "safe_stop") and not np.any(self._u):
            pwm = (0.0, 0.0)  # at rest: zero duty, not the GP's value at u = 0
        else:
            pwm = tuple(float(p) for p in ctl.gp.pwm(self._u))
        lat.since("gp", t3)
        total = lat.since("step", t_step) - t_step
        if len(lat.samples.get("perception", ())) > n_perceived:
            lat.add("step_frame", total)  # the steps that ran perception (camera rate)
        if total > self.budget:
            self.events.add(t, "step_overrun", f"{total * 1e3:.1f} ms > {self.budget * 1e3:.1f} ms")
        return StepOutput(t, self.mode, self.active, self._u.copy(), pwm, status, plan, pred)

    def _perceive(self, t: float) -> Prediction | None:
        """Perception on the waiting frame once odometry and IMU have passed its time; with a
        ``worker`` (the DDS node's perception thread) the frame is handed to it and the step
        takes the newest prediction it has finished, never waiting for one."""
        job = self._frame_job(t)
        if self.worker is not None:
            if job is not None:
                self.worker.submit(job)
            done = self.worker.take()
            return None if done is None else self._finish(*done)
        return None if job is None else self._finish(*self.run_job(job))

    def _frame_job(self, t: float) -> FrameJob | None:
        """The waiting frame with its IMU window and pose, once they exist (cheap, this thread)."""
        f = self._pending
        if f is None:
            return None
        lat = self.latency
        if t - f.t > self.settings.sensor_timeout_s:
            self._pending = None
            self.events.count("frames_expired")
            return None
        last = self.odom.last()
        if last is None or last[0] < f.t:
            return None  # odometry has not reached the frame's time yet
        t0 = lat.start()
        win = self.imu.window(f.t)
        lat.since("imu_window", t0)
        if isinstance(win, str) and win == "imu_pending":
            return None  # the IMU has not reached it yet
        self._pending = None
        if isinstance(win, str):
            self.events.count(f"sample_{win}")
            return None
        pose = frame_pose(f.t, f.cam, self.odom.view(), self.cfg)
        if isinstance(pose, str):
            self.events.count(f"sample_{pose}")
            return None
        return FrameJob(f, win, pose)

    def run_job(self, job: FrameJob) -> tuple:
        """The patch and the prediction of one frame job: touches no loop state, so a thread of
        its own may run it; (job, patch, prediction, error, patch s, perception s)."""
        f, t0 = job.frame, time.perf_counter()
        try:
            patch = frame_patch(f.msg, f.img_type, f.cam, job.pose[1], job.pose[0], self.cfg)
        except ValueError as exc:
            return job, None, None, str(exc), time.perf_counter() - t0, 0.0
        t1 = time.perf_counter()
        pred = self.perception(f.t, patch, job.window)
        return job, patch, pred, None, t1 - t0, time.perf_counter() - t1

    def _finish(self, job, patch, pred, error, patch_s, perception_s) -> Prediction | None:
        """A job's result into the loop: timings, events, the prediction callback."""
        f = job.frame
        self.latency.add("patch", patch_s)
        if error is not None:
            self.events.add(f.t, "image_decode_error", error)
            return None
        self.latency.add("perception", perception_s)
        if self.samples is not None:
            self.samples.append(Sample(f.t, patch, job.window))
        if pred.terrain is None:
            self.events.add(f.t, "model_nan", "non-finite probabilities: no prediction")
        self.events.count("predictions")
        if self.on_prediction is not None:
            self.on_prediction(pred)
        return pred

    def _update_mode(self, t: float) -> None:
        """normal → hold → fallback → stop as the camera or IMU stays stale, and back."""
        s = self.settings
        start = self._t_start
        last = {"camera": max(self._t_frame, start), "imu": max(self.imu.t_imu, start)}
        # a sensor that never reported counts as stale from the first step
        if self._t_frame == -math.inf and t - start >= s.sensor_timeout_s:
            last["camera"] = start
        stale = {k for k, v in last.items() if t - v >= s.sensor_timeout_s}
        for k in stale - self._stale:
            self.events.add(t, f"{k}_stale", f"nothing new for {t - last[k]:.2f} s")
        for k in self._stale - stale:
            self.events.add(t, f"{k}_recovered", "")
        self._stale = stale
        age = max((t - last[k] for k in stale), default=0.0)
        mode = "normal"
        if stale:
            mode = "hold"
            if age >= s.fallback_after_s:
                mode = "fallback"
            if age >= s.stop_after_s:
                mode = "stop"
        if mode != self.mode:
            self.events.add(t, f"mode_{mode}", f"{self.mode} -> {mode}")
            self.mode = mode


def _rollout(x0: np.ndarray, plan: np.ndarray, ts: float) -> np.ndarray:
    """The NMPC's planned states (N, 3) from x0 under its planned inputs (eq. (5), Euler)."""
    out = np.empty((len(plan), 3))
    x, y, th = x0
    for i, (v, w) in enumerate(plan):
        x, y, th = x + v * math.cos(th) * ts, y + v * math.sin(th) * ts, th + w * ts
        out[i] = (x, y, th)
    return out
