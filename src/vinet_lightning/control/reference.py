"""Time-parametrised reference trajectories at the robot's scale (straight, circle, eight, …)."""

from __future__ import annotations

import dataclasses

import numpy as np

from vinet_lightning.errors import ConfigError, UserError

__all__ = ["SHAPES", "Reference", "ReferenceSpec", "make_reference"]

SHAPES = ("straight", "circle", "figure_eight", "lane_change", "s_curve")


@dataclasses.dataclass
class ReferenceSpec:
    """One reference (conf/control/references.yaml): a shape, its size and its speed profile."""

    shape: str
    """One of straight, circle, figure_eight, lane_change, s_curve."""
    speed: float = 0.3
    """Cruise speed along the path (m/s)."""
    accel: float = 0.4
    """Ramp at start and end (m/s²): the robot starts and ends at rest."""
    length: float = 4.0
    """Straight, lane change, S-curve: length along x (m)."""
    radius: float = 1.0
    """Circle radius; figure eight: half width (m)."""
    offset: float = 0.5
    """Lane change: lateral offset; S-curve: amplitude (m)."""
    loops: float = 1.0
    """Circle and figure eight: number of loops; S-curve: number of sine periods."""

    def __post_init__(self) -> None:
        if self.shape not in SHAPES:
            raise ConfigError(f"shape: {self.shape!r} is not one of {', '.join(SHAPES)}")
        if not (self.speed > 0 and self.accel > 0 and self.length > 0 and self.radius > 0):
            raise ConfigError("speed, accel, length and radius must be > 0")


def _path(spec: ReferenceSpec, n: int = 4001) -> np.ndarray:
    """Dense points (n, 2) of the geometric path, starting at the origin heading +x."""
    s = np.linspace(0.0, 1.0, n)
    if spec.shape == "straight":
        return np.stack([spec.length * s, 0.0 * s], 1)
    if spec.shape == "circle":
        phi = 2.0 * np.pi * spec.loops * s
        return np.stack([spec.radius * np.sin(phi), spec.radius * (1.0 - np.cos(phi))], 1)
    if spec.shape == "figure_eight":
        # lemniscate of Gerono, rotated so it leaves the origin along +x
        phi = 2.0 * np.pi * spec.loops * s
        x, y = spec.radius * np.sin(phi), 0.5 * spec.radius * np.sin(2.0 * phi)
        c, sn = np.cos(-np.pi / 4), np.sin(-np.pi / 4)
        return np.stack([c * x - sn * y, sn * x + c * y], 1)
    x = spec.length * s
    if spec.shape == "lane_change":
        # straight, a smooth (quintic) change over the middle third, straight again
        z = np.clip((x - spec.length / 3.0) / (spec.length / 3.0), 0.0, 1.0)
        return np.stack([x, spec.offset * (10 * z**3 - 15 * z**4 + 6 * z**5)], 1)
    # s_curve: `loops` sine periods (one by default), starting tangent to +x after a ramp-in of
    # the amplitude
    z = x / spec.length
    return np.stack(
        [x, spec.offset * np.sin(2.0 * np.pi * spec.loops * z) * np.sin(np.pi * z) ** 2], 1
    )


@dataclasses.dataclass
class Reference:
    """States [x, y, θ] and inputs [v, ω] on a dense time grid; θ is unwrapped (continuous)."""

    name: str
    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    theta: np.ndarray
    v: np.ndarray
    w: np.ndarray

    @property
    def duration(self) -> float:
        """Time (s) at which the reference comes to rest at its end point."""
        return float(self.t[-1])

    def states(self, times: np.ndarray) -> np.ndarray:
        """Reference states (m, 3) at ``times``; after the end it holds the final pose."""
        tt = np.clip(np.asarray(times, dtype=float), self.t[0], self.t[-1])
        return np.stack([np.interp(tt, self.t, a) for a in (self.x, self.y, self.theta)], axis=-1)

    def inputs(self, times: np.ndarray) -> np.ndarray:
        """Feed-forward inputs (m, 2) at ``times`` (zero after the end)."""
        tt = np.asarray(times, dtype=float)
        out = np.stack([np.interp(tt, self.t, a) for a in (self.v, self.w)], axis=-1)
        out[tt > self.t[-1]] = 0.0
        return out

    def start_pose(self) -> tuple[float, float, float]:
        """Initial pose (x, y, θ): where the robot is placed for a run."""
        return float(self.x[0]), float(self.y[0]), float(self.theta[0])

    def transformed(self, x0: float, y0: float, yaw0: float) -> Reference:
        """The same reference moved so it starts at (x0, y0) heading yaw0."""
        c, s = np.cos(yaw0), np.sin(yaw0)
        return dataclasses.replace(
            self,
            x=x0 + c * self.x - s * self.y,
            y=y0 + s * self.x + c * self.y,
            theta=self.theta + yaw0,
        )

    def check_feasible(
        self, u_min: np.ndarray, u_max: np.ndarray, du_max: np.ndarray, where: str = ""
    ) -> None:
        """Raise UserError if the reference needs inputs or input rates outside the bounds."""
        label = where or f"reference {self.name!r}"
        for arr in (self.x, self.y, self.theta, self.v, self.w):
            if not np.isfinite(arr).all():
                i = int(np.argmax(~np.isfinite(arr)))
                raise UserError(f"{label}: NaN/inf at t = {self.t[i]:.2f} s; fix its definition")
        u = np.stack([self.v, self.w], 1)
        dt = np.diff(self.t)
        rate = np.abs(np.diff(u, axis=0)) / dt[:, None]
        names = ("v", "ω")
        for j in range(2):
            lo, hi = u[:, j].min(), u[:, j].max()
            if lo < u_min[j] - 1e-9 or hi > u_max[j] + 1e-9:
                i = int(np.argmax(np.maximum(u_min[j] - u[:, j], u[:, j] - u_max[j])))  # worst
                raise UserError(
                    f"{label}: needs {names[j]} = {u[i, j]:.3f} at t = {self.t[i]:.2f} s, outside "
                    f"the controller's bounds [{u_min[j]:.3f}, {u_max[j]:.3f}] "
                    "(conf/control/nmpc.yaml u_min/u_max); slow the reference down or widen them"
                )
            if rate[:, j].max() > du_max[j] * 1.05 + 1e-9:
                i = int(np.argmax(rate[:, j]))
                raise UserError(
                    f"{label}: changes {names[j]} at {rate[i, j]:.3f}/s at t = {self.t[i]:.2f} s, "
                    f"faster than du_max = {du_max[j]:.3f}/s (conf/control/nmpc.yaml); lower its "
                    "speed or accel"
                )


def make_reference(spec: ReferenceSpec, name: str | None = None, dt: float = 0.01) -> Reference:
    """Sample the path of ``spec`` with a trapezoidal speed profile along its arc length."""
    pts = _path(spec)
    seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    arc = np.concatenate([[0.0], np.cumsum(seg)])
    total = float(arc[-1])
    vmax, acc = spec.speed, spec.accel
    t_ramp = vmax / acc
    if acc * t_ramp**2 > total:  # too short to reach cruise speed: a triangle profile
        t_ramp = np.sqrt(total / acc)
        vmax = acc * t_ramp
    t_cruise = (total - acc * t_ramp**2) / vmax
    t_end = 2.0 * t_ramp + t_cruise
    t = np.arange(0.0, t_end + dt / 2, dt)
    s = np.where(
        t < t_ramp,
        0.5 * acc * t**2,
        np.where(
            t < t_ramp + t_cruise,
            0.5 * acc * t_ramp**2 + vmax * (t - t_ramp),
            total - 0.5 * acc * np.maximum(t_end - t, 0.0) ** 2,
        ),
    )
    s = np.clip(s, 0.0, total)
    x, y = np.interp(s, arc, pts[:, 0]), np.interp(s, arc, pts[:, 1])
    # heading from the path's tangent (not from the time samples, which stall at rest)
    tang = np.gradient(pts, arc, axis=0)
    theta_path = np.unwrap(np.arctan2(tang[:, 1], tang[:, 0]))
    theta = np.interp(s, arc, theta_path)
    v = np.gradient(s, t)
    w = np.gradient(theta, t)
    return Reference(name or spec.shape, t, x, y, theta, v, w)
