"""Drivers: what commands the robot. A ``Driver`` maps (time, odometry) to a ``Command``.

The NMPC of the control package plugs in through the same protocol. Built in: random PWM
excitation (GP data), a wandering driver (perception logs), a pure-pursuit path tracker, and a
zero driver. ``NominalInverse`` is the terrain-agnostic cmd_vel -> PWM map the simple drivers use.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from vinet_lightning.errors import ConfigError
from vinet_lightning.sim.robot import Robot

__all__ = [
    "Command",
    "Driver",
    "ExcitationDriver",
    "NominalInverse",
    "Odom",
    "PurePursuitDriver",
    "WanderDriver",
    "ZeroDriver",
]


@dataclass(frozen=True)
class Odom:
    """What a driver sees each control tick: pose (odom frame) and body twist (v, w)."""

    t: float
    x: float
    y: float
    yaw: float
    v: float
    w: float


@dataclass(frozen=True)
class Command:
    """A driver's output: per-track duty (left, right) in [-1, 1]; optionally the cmd_vel
    (v, w) it was derived from and a reference path ``plan`` (N x 2 of x, y or N x 3 of
    t, x, y; published on /plan whenever a new array object is returned)."""

    pwm: tuple[float, float]
    cmd_vel: tuple[float, float] | None = None
    plan: np.ndarray | None = None


@runtime_checkable
class Driver(Protocol):
    """Anything with ``reset(state)`` and ``command(t, odom) -> Command``."""

    def reset(self, state: Odom) -> None:
        """Called once with the start state before the first ``command``."""

    def command(self, t: float, odom: Odom) -> Command:
        """The command to apply from time ``t`` until the next control tick."""


class NominalInverse:
    """cmd_vel (v, w) -> PWM with a nominal, terrain-agnostic model (ICR chi, full-duty speed,
    deadband compensation): what a robot without terrain models would do."""

    def __init__(self, robot: Robot):
        n = robot.nominal
        self.half_track = 0.5 * n.icr_expansion * robot.body.gauge
        self.v_full, self.deadband = n.track_speed_at_full_duty, n.deadband

    def __call__(self, v: float, w: float) -> tuple[float, float]:
        """Duties (left, right) for a body twist (v, w); if a track would exceed full duty, both
        are scaled down together so that the path curvature is kept."""
        speeds = [(v - w * self.half_track) / self.v_full, (v + w * self.half_track) / self.v_full]
        peak = max(abs(speeds[0]), abs(speeds[1]))
        if peak > 1.0:
            speeds = [d / peak for d in speeds]
        out = []
        for d in speeds:
            if abs(d) > 1e-3:
                d = math.copysign(self.deadband + (1 - self.deadband) * abs(d), d)
            out.append(float(min(max(d, -1.0), 1.0)))
        return out[0], out[1]


class ZeroDriver:
    """Zero PWM: the robot stays where it is."""

    def reset(self, state: Odom) -> None:
        """Nothing to reset."""

    def command(self, t: float, odom: Odom) -> Command:
        """Always (0, 0)."""
        return Command(pwm=(0.0, 0.0))


def _home_bias(odom: Odom, bounds, margin: float) -> float:
    """Signed heading error towards the centre of ``bounds`` when within ``margin`` of an edge
    (0 well inside): drivers steer back before they leave the world."""
    x0, x1, y0, y1 = bounds
    near = min(odom.x - x0, x1 - odom.x, odom.y - y0, y1 - odom.y)
    if near > margin:
        return 0.0
    cx, cy = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
    err = math.remainder(math.atan2(cy - odom.y, cx - odom.x) - odom.yaw, math.tau)
    return err * min(1.0, (margin - near) / margin + 0.3)


class ExcitationDriver:
    """Smooth random PWM covering the operating range, for fitting per-terrain GPs.

    Targets (common mode, differential) are drawn every ``hold_s`` (random in a range) and
    approached with a first-order filter; near the world's edge the differential turns the
    robot home.
    """

    def __init__(
        self,
        robot: Robot,
        bounds,
        seed: int = 0,
        hold_s=(0.8, 2.5),
        reverse_prob: float = 0.08,
        tau_s: float = 0.3,
        margin: float = 2.0,
    ):
        self.rng = np.random.default_rng(seed)
        self.bounds, self.hold_s, self.reverse_prob = bounds, hold_s, reverse_prob
        self.tau_s, self.margin, self.dt = tau_s, margin, 1.0 / robot.rates.control_hz
        self.pwm = np.zeros(2)

    def reset(self, state: Odom) -> None:
        """Start from zero PWM with a fresh target."""
        self.pwm[:] = 0.0
        self._next_target(state.t)

    def _next_target(self, t: float) -> None:
        rng = self.rng
        common = rng.uniform(0.15, 1.0) * (-1 if rng.random() < self.reverse_prob else 1)
        diff = rng.uniform(-0.7, 0.7) if rng.random() < 0.85 else rng.choice([-1.0, 1.0]) * 0.9
        self.target = np.array([common - 0.5 * diff, common + 0.5 * diff])
        self.target = np.clip(self.target, -1.0, 1.0)
        self.t_next = t + rng.uniform(*self.hold_s)

    def command(self, t: float, odom: Odom) -> Command:
        """Filtered random duties; homing near the edge."""
        if t >= self.t_next:
            self._next_target(t)
        target = self.target.copy()
        home = _home_bias(odom, self.bounds, self.margin)
        if home:
            common = max(abs(target.mean()), 0.35)
            target = np.array([common - 0.6 * home, common + 0.6 * home]).clip(-1, 1)
        self.pwm += (target - self.pwm) * (1.0 - math.exp(-self.dt / self.tau_s))
        return Command(pwm=(float(self.pwm[0]), float(self.pwm[1])))


class WanderDriver:
    """Varied but realistic driving for perception logs: speed 0.2-0.6 m/s and turn rate as
    smooth random processes (Ornstein-Uhlenbeck), homing near the edge; cmd_vel -> PWM by
    ``NominalInverse``."""

    def __init__(
        self,
        robot: Robot,
        bounds,
        seed: int = 0,
        v_range=(0.2, 0.6),
        w_max: float = 0.8,
        margin: float = 2.0,
        tau_s: float = 2.5,
    ):
        self.rng = np.random.default_rng(seed)
        self.inverse = NominalInverse(robot)
        self.bounds, self.v_range, self.w_max, self.margin = bounds, v_range, w_max, margin
        self.dt, self.tau_s = 1.0 / robot.rates.control_hz, tau_s

    def reset(self, state: Odom) -> None:
        """Random initial speed and turn rate."""
        self.v = self.rng.uniform(*self.v_range)
        self.w = 0.0

    def command(self, t: float, odom: Odom) -> Command:
        """One step of the random processes, then the nominal inverse kinematics."""
        a = self.dt / self.tau_s
        lo, hi = self.v_range
        mid, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
        self.v += a * (mid - self.v) + half * math.sqrt(2 * a) * 0.8 * self.rng.standard_normal()
        self.v = min(max(self.v, lo), hi)
        self.w += -a * self.w + 0.5 * self.w_max * math.sqrt(2 * a) * self.rng.standard_normal()
        self.w = min(max(self.w, -self.w_max), self.w_max)
        w = self.w
        home = _home_bias(odom, self.bounds, self.margin)
        if home:
            w = min(max(1.5 * home, -self.w_max), self.w_max)
            self.w = 0.5 * self.w + 0.5 * w
        v = self.v
        return Command(pwm=self.inverse(v, w), cmd_vel=(v, w))


class PurePursuitDriver:
    """A simple path tracker: pure pursuit on the path (x, y) at constant speed with a PI
    correction of the speed from odometry, cmd_vel -> PWM by ``NominalInverse``. Stops at the
    end of the path."""

    def __init__(
        self,
        robot: Robot,
        path: np.ndarray,
        speed: float = 0.4,
        lookahead: float = 0.5,
        w_max: float = 1.2,
        k_i: float = 0.5,
    ):
        path = np.asarray(path, dtype=float)
        self.xy = path[:, -2:]
        self.plan = path
        self.inverse = NominalInverse(robot)
        self.speed, self.lookahead, self.w_max, self.k_i = speed, lookahead, w_max, k_i
        self.dt = 1.0 / robot.rates.control_hz
        seg = np.linalg.norm(np.diff(self.xy, axis=0), axis=1)
        self.s = np.concatenate([[0.0], np.cumsum(seg)])

    def reset(self, state: Odom) -> None:
        """Start at the path's beginning."""
        self.i = 0
        self.v_int = 0.0
        self._sent_plan = False

    def command(self, t: float, odom: Odom) -> Command:
        """Pure pursuit towards the lookahead point; zero at the end of the path."""
        plan = None if self._sent_plan else self.plan
        self._sent_plan = True
        # nearest point ahead of the last one (monotone progress along the path)
        j = min(self.i + 200, len(self.xy))
        d = np.hypot(self.xy[self.i : j, 0] - odom.x, self.xy[self.i : j, 1] - odom.y)
        self.i += int(np.argmin(d))
        if self.s[-1] - self.s[self.i] < 0.05:
            return Command(pwm=(0.0, 0.0), cmd_vel=(0.0, 0.0), plan=plan)
        k = int(np.searchsorted(self.s, self.s[self.i] + self.lookahead))
        tx, ty = self.xy[min(k, len(self.xy) - 1)]
        dx, dy = tx - odom.x, ty - odom.y
        c, s = math.cos(odom.yaw), math.sin(odom.yaw)
        lx, ly = c * dx + s * dy, -s * dx + c * dy
        v = min(self.speed, 0.3 + self.s[-1] - self.s[self.i])
        w = min(max(2.0 * v * ly / max(lx * lx + ly * ly, 1e-6), -self.w_max), self.w_max)
        self.v_int = min(max(self.v_int + self.k_i * (v - odom.v) * self.dt, -0.3), 0.3)
        return Command(pwm=self.inverse(v + self.v_int, w), cmd_vel=(v, w), plan=plan)


def reference_path(kind: str, start=(0.0, 0.0, 0.0), size: float = 2.0, step: float = 0.02):
    """A built-in reference path (N x 2) starting at ``start`` (x, y, yaw): ``line``, ``circle``,
    ``figure8`` or ``sine``, scaled by ``size`` metres."""

    n = 2000
    u = np.linspace(0.0, 1.0, n)
    if kind == "line":
        pts = np.stack([u * 4 * size, 0 * u], axis=1)
    elif kind == "circle":
        a = u * 2 * np.pi
        pts = np.stack([size * np.sin(a), size * (1 - np.cos(a))], axis=1)
    elif kind == "figure8":
        a = u * 2 * np.pi
        pts = np.stack([size * np.sin(a), 0.5 * size * np.sin(2 * a)], axis=1)
    elif kind == "sine":
        pts = np.stack([u * 4 * size, 0.3 * size * np.sin(u * 4 * np.pi)], axis=1)
    else:
        raise ConfigError(f"unknown path {kind!r}; valid paths: line, circle, figure8, sine")
    x0, y0, yaw = start
    c, s = math.cos(yaw), math.sin(yaw)
    xy = np.stack([x0 + c * pts[:, 0] - s * pts[:, 1], y0 + s * pts[:, 0] + c * pts[:, 1]], 1)
    seg = np.linalg.norm(np.diff(xy, axis=0), axis=1)
    s_cum = np.concatenate([[0.0], np.cumsum(seg)])
    s_new = np.arange(0.0, s_cum[-1], step)
    return np.stack([np.interp(s_new, s_cum, xy[:, 0]), np.interp(s_new, s_cum, xy[:, 1])], 1)
