"""The IMU: specific force and angular rate in imu_link from the motion, the terrain under the
tracks (through a compliance-dependent suspension), drivetrain vibration, gravity, noise, bias."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from vinet_lightning.sim.robot import Robot
from vinet_lightning.sim.roughness import TrackProfile, make_track_profile
from vinet_lightning.sim.world import World

__all__ = ["ImuData", "ImuNoise", "ImuStream", "imu_times", "make_profiles", "simulate_imu"]

G = 9.81


@dataclass
class ImuData:
    """IMU samples: times (s), specific force (m/s^2), rate (rad/s), orientation (x, y, z, w)."""

    t: np.ndarray  # (N,)
    accel: np.ndarray  # (N, 3)
    gyro: np.ndarray  # (N, 3)
    quat: np.ndarray  # (N, 4)


@dataclass
class ImuNoise:
    """The random draws of one IMU log, in the order ``simulate_imu`` has always made them (so
    drawing them up front for a whole run keeps every recorded log unchanged). Rows are IMU
    samples; a prefix of the samples gives the same IMU values as the whole run (live sensors)."""

    motor: np.ndarray  # (N, 3) broadband drivetrain vibration
    accel_white: np.ndarray  # (N, 3)
    gyro_white: np.ndarray  # (N, 3)
    accel_bias: np.ndarray  # (3,) turn-on bias
    accel_walk: np.ndarray  # (N, 3) bias random-walk increments
    gyro_bias: np.ndarray  # (3,)
    gyro_walk: np.ndarray  # (N, 3)

    @classmethod
    def draw(cls, n: int, rng: np.random.Generator) -> ImuNoise:
        """Draw the noise of ``n`` IMU samples from ``rng``."""
        motor = rng.standard_normal((n, 3))
        accel_white = rng.standard_normal((n, 3))
        gyro_white = rng.standard_normal((n, 3))
        accel_bias = rng.standard_normal(3)
        accel_walk = rng.standard_normal((n, 3))
        gyro_bias = rng.standard_normal(3)
        gyro_walk = rng.standard_normal((n, 3))
        return cls(motor, accel_white, gyro_white, accel_bias, accel_walk, gyro_bias, gyro_walk)

    def __len__(self) -> int:
        return len(self.motor)


def imu_times(t_end: float, rate_hz: float) -> np.ndarray:
    """IMU sample times (s) of a history ending at ``t_end``."""
    return np.arange(0.0, t_end + 1e-9, 1.0 / rate_hz)


def make_profiles(
    world: World, robot: Robot, rng: np.random.Generator
) -> list[tuple[TrackProfile, TrackProfile]]:
    """Per terrain of the world, independent (left, right) track profiles."""
    return [
        (
            make_track_profile(t.physical.roughness, robot.body, rng),
            make_track_profile(t.physical.roughness, robot.body, rng),
        )
        for t in world.terrains
    ]


def _by_terrain(idx: np.ndarray, s: np.ndarray, profiles, side: int, which: str) -> np.ndarray:
    out = np.zeros_like(s)
    for k in np.unique(idx):
        m = idx == k
        out[m] = profiles[k][side].sample(s[m], which)
    return out


def simulate_imu(
    history: dict[str, np.ndarray],
    world: World,
    robot: Robot,
    profiles,
    rng: np.random.Generator | None,
    noise: ImuNoise | None = None,
) -> ImuData:
    """IMU samples at ``robot.imu.rate_hz`` over the physics ``history`` (columns by name).

    The noise is drawn from ``rng``, or taken from ``noise`` (drawn for at least as many samples,
    e.g. for a whole run while its history is still growing: every sample but the last then
    equals the whole run's; the last needs the next one for its rate of change).
    """
    n = len(imu_times(history["t"][-1], robot.imu.rate_hz))
    if noise is None:
        noise = ImuNoise.draw(n, rng)
    return ImuStream(world, robot, profiles, noise).advance(history, final=True)


class ImuStream:
    """:func:`simulate_imu` for a history that is still growing (a run in progress).

    Every quantity of a sample depends only on the motion up to the next IMU sample: the
    interpolation and the terrain lookups are pointwise, rates of change are central differences
    (one-sided at the ends), and the suspension and the bias walks are recursions. So each call of
    :meth:`advance` computes only the samples that became final since the last one, carrying the
    recursions' state, and gives exactly the values (bit for bit) of :func:`simulate_imu` over the
    whole run. Cost per call: the new samples, not the history (the live sensors call it at
    every control tick).
    """

    def __init__(self, world: World, robot: Robot, profiles, noise: ImuNoise) -> None:
        self.world, self.robot, self.profiles, self.noise = world, robot, profiles, noise
        self.n_final = 0  # samples handed out so far
        self._sus: list[tuple[float, float]] | None = None  # suspension (x, v) per channel
        self._walk = (np.zeros(3), np.zeros(3))  # accel, gyro bias walks at the last final sample

    def advance(self, history: dict[str, np.ndarray], final: bool = False) -> ImuData:
        """The samples that became final with this ``history`` (all that remain if ``final``:
        the run has ended, the newest sample takes a one-sided rate of change)."""
        cfg, body, sus, world = self.robot.imu, self.robot.body, self.robot.suspension, self.world
        t_h = history["t"]
        dt = 1.0 / cfg.rate_hz
        t_all = imu_times(t_h[-1], cfg.rate_hz)
        n = len(t_all)
        if len(self.noise) < n:
            raise ValueError(f"noise drawn for {len(self.noise)} IMU samples, history needs {n}")
        a = self.n_final
        b = n if final else n - 1  # samples [a, b) become final
        lo, hi = max(a - 1, 0), min(b + 1, n)  # with their neighbours for the rates of change
        if b <= a or hi - lo < 2:
            empty = np.zeros((0, 3))
            return ImuData(t=t_all[:0], accel=empty, gyro=empty, quat=np.zeros((0, 4)))
        t = t_all[lo:hi]
        keep = slice(a - lo, b - lo)
        h = {
            k: np.interp(t, t_h, v) for k, v in history.items() if k not in ("t", "terrain", "yaw")
        }
        yaw = np.interp(t, t_h, np.unwrap(history["yaw"]))
        half_b = 0.5 * body.gauge
        c, s = np.cos(yaw), np.sin(yaw)
        # terrain under each track (transitions can put the two tracks on different ground)
        idx_l = world.terrain_index_at(h["x"] - s * half_b, h["y"] + c * half_b)
        idx_r = world.terrain_index_at(h["x"] + s * half_b, h["y"] - c * half_b)
        idx_c = world.terrain_index_at(h["x"], h["y"])
        profiles = self.profiles
        z_l = _by_terrain(idx_l, h["s_l"], profiles, 0, "heave")
        z_r = _by_terrain(idx_r, h["s_r"], profiles, 1, "heave")
        p_l = _by_terrain(idx_l, h["s_l"], profiles, 0, "pitch")
        p_r = _by_terrain(idx_r, h["s_r"], profiles, 1, "pitch")
        # The pitch input flips with the direction of travel (the front half leads).
        direction = np.where(h["v"] >= 0, 1.0, -1.0)
        inputs = np.stack(
            [0.5 * (z_l + z_r), 0.5 * (p_l + p_r) * direction, (z_l - z_r) / body.gauge]
        )
        d_inputs = np.gradient(inputs, dt, axis=1)
        h = {k: v[keep] for k, v in h.items()}
        yaw, inputs, d_inputs, idx_c = yaw[keep], inputs[:, keep], d_inputs[:, keep], idx_c[keep]
        compliance = np.array([tt.physical.compliance for tt in world.terrains])[idx_c]
        wn = (
            2
            * np.pi
            * (sus.natural_freq_hard + (sus.natural_freq_soft - sus.natural_freq_hard) * compliance)
        )
        zeta = sus.damping_hard + (sus.damping_soft - sus.damping_hard) * compliance
        pos, vel, acc, self._sus = _suspension(inputs, d_inputs, wn, zeta, dt, self._sus)
        z_acc, pitch, roll = acc[0], pos[1], pos[2]
        pitch_rate, roll_rate, pitch_acc, roll_acc = vel[1], vel[2], acc[1], acc[2]

        # track links hit the ground at v/p Hz; hard ground transmits more of it
        v_tr = 0.5 * (np.abs(h["v_l"]) + np.abs(h["v_r"]))
        link = (
            body.link_vibration
            * (1.0 - 0.8 * compliance)
            * (v_tr / 0.5)
            * np.sin(2 * np.pi * 0.5 * (h["s_l"] + h["s_r"]) / body.link_pitch)
        )
        noise = self.noise
        v_full = self.robot.motor.no_load_speed * body.sprocket_radius
        motor = cfg.motor_vibration * (v_tr / v_full)[:, None] * noise.motor[a:b]
        motor *= np.array([0.5, 0.5, 1.0])

        lever = cfg.mount_xyz[2]
        ax = h["vdot"] + lever * pitch_acc + 0.3 * link + motor[:, 0]
        ay = h["v"] * h["w"] - lever * roll_acc + motor[:, 1]
        az = z_acc + link + motor[:, 2]
        # specific force = a - g expressed in the body: R(pitch, roll)^T (0, 0, g)
        cp, sp, cr, sr = np.cos(pitch), np.sin(pitch), np.cos(roll), np.sin(roll)
        accel = np.stack([ax - G * sp, ay + G * cp * sr, az + G * cp * cr], axis=1)
        gyro = np.stack([roll_rate, pitch_rate, h["w"]], axis=1)

        bw = math.sqrt(cfg.rate_hz / 2.0)
        accel += cfg.accel_noise_density * bw * noise.accel_white[a:b]
        gyro += cfg.gyro_noise_density * bw * noise.gyro_white[a:b]
        walk_scale = math.sqrt(dt / 100.0)  # wanders by about the instability over 100 s
        walk_a = _continued_cumsum(
            self._walk[0], cfg.accel_bias_instability * walk_scale * noise.accel_walk[a:b]
        )
        walk_g = _continued_cumsum(
            self._walk[1], cfg.gyro_bias_instability * walk_scale * noise.gyro_walk[a:b]
        )
        self._walk = (walk_a[-1], walk_g[-1])
        accel += cfg.accel_bias_sigma * noise.accel_bias + walk_a
        gyro += cfg.gyro_bias_sigma * noise.gyro_bias + walk_g
        self.n_final = b
        return ImuData(t=t_all[a:b], accel=accel, gyro=gyro, quat=_quat(roll, pitch, yaw))


def _continued_cumsum(prev: np.ndarray, x: np.ndarray) -> np.ndarray:
    """``np.cumsum(x, axis=0)`` continued from the running sum ``prev`` (the same additions in
    the same order as one cumsum over the whole run: identical values)."""
    return np.cumsum(np.concatenate([prev[None, :], x]), axis=0)[1:]


def _suspension(
    u: np.ndarray,
    du: np.ndarray,
    wn: np.ndarray,
    zeta: np.ndarray,
    dt: float,
    state: list[tuple[float, float]] | None = None,
):
    """Body response to ground input per channel: x'' = wn^2 (u - x) + 2 zeta wn (u' - x'),
    semi-implicit Euler (stable for wn*dt < 2); wn, zeta vary with the terrain underneath.
    ``state``: (x, v) per channel after the previous sample (None: at rest on the first input).
    Returns pos, vel, acc and the state after the last sample."""
    n = u.shape[1]
    pos, vel, acc = np.zeros_like(u), np.zeros_like(u), np.zeros_like(u)
    k1 = (wn * wn).tolist()
    k2 = (2 * zeta * wn).tolist()
    out_state = []
    for ch in range(u.shape[0]):
        uu, dd = u[ch].tolist(), du[ch].tolist()
        x, v = (uu[0], 0.0) if state is None else state[ch]
        px, pv, pa = [0.0] * n, [0.0] * n, [0.0] * n
        for i in range(n):
            a = k1[i] * (uu[i] - x) + k2[i] * (dd[i] - v)
            v += a * dt
            x += v * dt
            px[i], pv[i], pa[i] = x, v, a
        pos[ch], vel[ch], acc[ch] = px, pv, pa
        out_state.append((x, v))
    return pos, vel, acc, out_state


def _quat(roll: np.ndarray, pitch: np.ndarray, yaw: np.ndarray) -> np.ndarray:
    """(x, y, z, w) quaternions of ZYX Euler angles."""
    cr, sr = np.cos(roll / 2), np.sin(roll / 2)
    cp, sp = np.cos(pitch / 2), np.sin(pitch / 2)
    cy, sy = np.cos(yaw / 2), np.sin(yaw / 2)
    return np.stack(
        [
            sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
            cr * cp * cy + sr * sp * sy,
        ],
        axis=1,
    )
