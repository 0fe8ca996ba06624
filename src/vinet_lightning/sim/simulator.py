"""The closed loop: a driver commands PWM at the control rate, physics integrates at its rate."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from vinet_lightning.errors import UserError
from vinet_lightning.sim.drivers import Command, Driver, Odom
from vinet_lightning.sim.live import LiveSensors
from vinet_lightning.sim.physics import TrackPhysics, terrain_coeffs
from vinet_lightning.sim.robot import Robot, load_robot
from vinet_lightning.sim.sensors import HISTORY_FIELDS
from vinet_lightning.sim.world import World, load_world

__all__ = ["Rollout", "Simulator", "rollout"]


@dataclass
class Rollout:
    """One closed-loop run, sampled at the control ticks (numpy arrays, times in seconds)."""

    t: np.ndarray  # (N,)
    pose: np.ndarray  # (N, 3) x, y, yaw in the odom (world) frame
    twist: np.ndarray  # (N, 2) true body v (m/s), w (rad/s)
    pwm: np.ndarray  # (N, 2) applied duty left, right (held until the next tick)
    cmd: np.ndarray  # (N, 2) cmd_vel v, w from the driver (NaN where it gave none)
    terrain: np.ndarray  # (N,) str: terrain under base_link
    world: str = ""
    seed: int = 0
    plans: list[tuple[float, np.ndarray]] = field(default_factory=list)  # (time, plan) events
    history: np.ndarray | None = None  # (M, len(HISTORY_FIELDS)) at the physics rate
    terrain_names: list[str] = field(default_factory=list)  # index -> name for history

    def column(self, name: str) -> np.ndarray:
        """A column of ``history`` by name (see HISTORY_FIELDS)."""
        if self.history is None:
            raise ValueError("this rollout was run without history (keep_history=False)")
        return self.history[:, HISTORY_FIELDS.index(name)]


class Simulator:
    """A robot in a world. ``run(driver, duration_s)`` gives a Rollout; sensors (IMU, camera)
    are produced from its physics-rate history by ``vinet_lightning.sim.record``.

    A driver with ``wants_sensors = True`` gets ``attach_sensors(live)`` before ``reset``: a
    :class:`~vinet_lightning.sim.live.LiveSensors` with the camera frames, IMU, odometry and PWM
    messages recorded so far, equal to what ``record`` writes for the same run."""

    def __init__(
        self,
        world: World | str,
        robot: Robot | None = None,
        seed: int = 0,
        imu: bool = True,
        camera: bool = True,
    ):
        self.world = load_world(world)
        self.robot = robot if robot is not None else load_robot()
        self.seed = int(seed)
        self.imu, self.camera = imu, camera
        self.coeffs = [terrain_coeffs(self.robot, t) for t in self.world.terrains]
        # independent, reproducible streams: odometry noise, IMU, camera, lighting, textures,
        # roughness profiles (so switching a sensor off does not change the others)
        seqs = np.random.SeedSequence(self.seed).spawn(6)
        self.rngs = dict(
            zip(
                ("odom", "imu", "camera", "lighting", "texture", "profile"),
                (np.random.default_rng(s) for s in seqs),
            )
        )

    def run(
        self,
        driver: Driver,
        duration_s: float,
        start_pose=None,
        keep_history: bool | None = None,
        progress: Callable[[float], None] | None = None,
    ) -> Rollout:
        """Drive for ``duration_s`` seconds from ``start_pose`` (x, y, yaw; default the world's)."""
        if not (
            isinstance(duration_s, (int, float)) and duration_s > 0 and math.isfinite(duration_s)
        ):
            raise UserError(f"duration_s: must be a positive number of seconds, got {duration_s!r}")
        if not isinstance(driver, Driver):
            raise UserError(f"driver: {type(driver).__name__} lacks reset(state)/command(t, odom)")
        keep = (self.imu or self.camera) if keep_history is None else keep_history
        rates, noise = self.robot.rates, self.robot.odom
        dt = 1.0 / rates.physics_hz
        n_steps = int(round(duration_s * rates.physics_hz))  # noqa: RUF046 (numpy 1.x round() gives a float)
        ctrl_dt = 1.0 / rates.control_hz
        x0, y0, yaw0 = start_pose if start_pose is not None else self.world.start
        phys = TrackPhysics(self.robot)
        phys.reset(x0, y0, yaw0)
        rng = self.rngs["odom"]
        rows, plans, hist = [], [], []
        if getattr(driver, "wants_sensors", False):
            # the driver reads sensor messages while it drives (a camera/IMU classifier in the
            # loop): they come from copies of the sensor generators and from the history so far,
            # so what is recorded afterwards stays as it would be without the hook
            keep = True
            driver.attach_sensors(LiveSensors(self, n_steps, hist, rows))
        driver.reset(Odom(0.0, phys.x, phys.y, phys.yaw, 0.0, 0.0))
        index_at, coeffs, step = self.world.index_at, self.coeffs, phys.step
        pwm_l = pwm_r = 0.0
        next_ctrl, k_ctrl, last_plan = 0.0, 0, None
        report_every = max(1, n_steps // 100)
        for i in range(n_steps + 1):
            t = i * dt
            ti = index_at(phys.x, phys.y)
            if keep:  # before the control tick: live sensors see the state at t
                hist.append(
                    (
                        t,
                        phys.x,
                        phys.y,
                        phys.yaw,
                        phys.v,
                        phys.w,
                        phys.vdot,
                        phys.s_l,
                        phys.s_r,
                        phys.v_l,
                        phys.v_r,
                        ti,
                    )
                )
            if t >= next_ctrl - 1e-9:
                odom = Odom(
                    t,
                    phys.x,
                    phys.y,
                    phys.yaw,
                    phys.v + noise.v_noise * rng.standard_normal(),
                    phys.w + noise.w_noise * rng.standard_normal(),
                )
                cmd = driver.command(t, odom)
                pwm_l, pwm_r = _check_command(cmd, t, driver)
                cv = cmd.cmd_vel if cmd.cmd_vel is not None else (math.nan, math.nan)
                rows.append(
                    (
                        t,
                        phys.x,
                        phys.y,
                        phys.yaw,
                        phys.v,
                        phys.w,
                        pwm_l,
                        pwm_r,
                        float(cv[0]),
                        float(cv[1]),
                        ti,
                    )
                )
                if cmd.plan is not None and cmd.plan is not last_plan:
                    plans.append((t, np.asarray(cmd.plan, dtype=float)))
                    last_plan = cmd.plan
                k_ctrl += 1
                next_ctrl = k_ctrl * ctrl_dt
            if i == n_steps:
                break
            step(pwm_l, pwm_r, coeffs[ti], dt)
            if progress is not None and i % report_every == 0:
                progress(t)
        r = np.asarray(rows, dtype=float)
        names = np.asarray(self.world.terrain_names)
        return Rollout(
            t=r[:, 0],
            pose=r[:, 1:4],
            twist=r[:, 4:6],
            pwm=r[:, 6:8],
            cmd=r[:, 8:10],
            terrain=names[r[:, 10].astype(int)],
            world=self.world.name,
            seed=self.seed,
            plans=plans,
            history=np.asarray(hist, dtype=float) if keep else None,
            terrain_names=list(self.world.terrain_names),
        )


def _check_command(cmd: Command, t: float, driver: Driver) -> tuple[float, float]:
    """The command's duties as floats; a malformed or non-finite command is the driver's error."""
    try:
        left, right = (float(v) for v in cmd.pwm)
    except (AttributeError, TypeError, ValueError):
        raise UserError(
            f"{type(driver).__name__}.command at t={t:.3f} s returned {cmd!r}; "
            f"expected Command(pwm=(left, right))"
        ) from None
    if not (math.isfinite(left) and math.isfinite(right)):
        raise UserError(
            f"{type(driver).__name__}.command at t={t:.3f} s gave a non-finite PWM "
            f"({left}, {right})"
        )
    return left, right


def rollout(
    world: World | str,
    driver: Driver,
    duration_s: float,
    seed: int = 0,
    start_pose=None,
    robot: Robot | None = None,
    keep_history: bool = False,
) -> Rollout:
    """Physics-only closed loop (no camera, no IMU): fast, for many controller runs."""
    sim = Simulator(world, robot=robot, seed=seed, imu=False, camera=False)
    return sim.run(driver, duration_s, start_pose=start_pose, keep_history=keep_history)
