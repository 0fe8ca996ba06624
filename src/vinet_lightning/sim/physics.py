"""Track-terrain physics: PWM -> DC motor -> sprocket speed -> slip -> ICR skid-steer -> pose.

Per track i (left l, right r), with duty d_i in [-1, 1]:
  deadband/saturation  e_i = sign(d)·max(|d| - d0, 0) / (1 - d0),  d0 = motor + terrain deadband
  DC motor             tau_m = tau_stall·(e_i - w_i / w_nl)         (linear torque-speed curve)
  load (Wong)          tau_l = r·[f_r·W/2·tanh(w_i/eps) ∓ (M_r/B)·tanh(omega/eps_w)],
                       M_r = mu_t·W·L/4 (outer track pushes, inner track brakes)
  sprocket             J·dw_i/dt = tau_m - tau_l
  slip                 V_i = r·w_i·(1 - i_i),  i_i = slip + slip_gain·|tau_l/r| / (W/2)
                                               + vibration_slip·r·|w_i|  (rough ground, material
                                               terrains; 0 for conf/sim/terrains.yaml)
  ICR kinematics       v = (V_l + V_r)/2,  omega = (V_r - V_l)/(chi·B)   (Mandow et al. 2007)

Scalar Python floats on purpose: one step is a few microseconds, much faster than numpy on
two-element arrays, which is what makes physics-only rollouts run hundreds of times real time.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from vinet_lightning.sim.robot import Robot
from vinet_lightning.sim.terrain_types import Terrain

__all__ = ["TerrainCoeffs", "TrackPhysics", "terrain_coeffs"]

G = 9.81
_EPS_SPROCKET = 0.5  # rad/s: smooth Coulomb friction of a track around standstill
_EPS_YAW = 0.2  # rad/s: smooth sign of the turning-resistance moment


@dataclass(frozen=True)
class TerrainCoeffs:
    """Per-terrain constants of the step, precomputed once per world."""

    deadband: float  # total duty deadband (drivetrain + terrain)
    roll_torque: float  # N·m per track: r·f_r·W/2
    turn_torque: float  # N·m per track: r·M_r/B
    slip: float
    slip_per_torque: float  # slip_gain / (r·W/2)
    chi_b: float  # chi·B
    slip_per_speed: float = 0.0  # vibration_slip·r: slip per rad/s of sprocket speed


def terrain_coeffs(robot: Robot, terrain: Terrain) -> TerrainCoeffs:
    """Precompute the step's constants for ``terrain`` on ``robot``."""
    b, p = robot.body, terrain.physical
    w = b.mass * G
    r = b.sprocket_radius
    m_r = p.turning_resistance * w * b.track_contact_length / 4.0
    return TerrainCoeffs(
        deadband=min(robot.motor.deadband + p.deadband, 0.9),
        roll_torque=r * p.rolling_resistance * w / 2.0,
        turn_torque=r * m_r / b.gauge,
        slip=p.slip,
        slip_per_torque=p.slip_gain / (r * w / 2.0),
        chi_b=p.icr_expansion * b.gauge,
        slip_per_speed=p.vibration_slip * r,
    )


class TrackPhysics:
    """The planar state of the robot and one explicit physics step (see module docstring)."""

    __slots__ = (
        "_inv_j",
        "_max_duty",
        "_r",
        "_tau_stall",
        "_w_nl",
        "s_l",
        "s_r",
        "v",
        "v_l",
        "v_r",
        "vdot",
        "w",
        "w_l",
        "w_r",
        "x",
        "y",
        "yaw",
    )

    def __init__(self, robot: Robot):
        m = robot.motor
        self._r = robot.body.sprocket_radius
        self._tau_stall, self._w_nl = m.stall_torque, m.no_load_speed
        self._inv_j, self._max_duty = 1.0 / m.inertia, m.max_duty
        self.reset(0.0, 0.0, 0.0)

    def reset(self, x: float, y: float, yaw: float) -> None:
        """Place the robot at rest at pose (x, y, yaw)."""
        self.x, self.y, self.yaw = float(x), float(y), float(yaw)
        self.w_l = self.w_r = 0.0  # sprocket speeds (rad/s)
        self.v_l = self.v_r = 0.0  # track ground speeds after slip (m/s)
        self.v = self.w = self.vdot = 0.0
        self.s_l = self.s_r = 0.0  # signed distance each track has moved over the ground (m)

    def step(self, duty_l: float, duty_r: float, c: TerrainCoeffs, dt: float) -> None:
        """Advance by ``dt`` seconds with duties (left, right) on terrain ``c``."""
        md, d0 = self._max_duty, c.deadband
        tanh = math.tanh
        turn = c.turn_torque * tanh(self.w / _EPS_YAW)
        w_l, w_r = self.w_l, self.w_r
        tau_l = c.roll_torque * tanh(w_l / _EPS_SPROCKET) - turn
        tau_r = c.roll_torque * tanh(w_r / _EPS_SPROCKET) + turn
        e_l = min(max(duty_l, -md), md)
        e_r = min(max(duty_r, -md), md)
        a = abs(e_l)
        e_l = math.copysign((a - d0) / (1.0 - d0), e_l) if a > d0 else 0.0
        a = abs(e_r)
        e_r = math.copysign((a - d0) / (1.0 - d0), e_r) if a > d0 else 0.0
        ts, wn, ij = self._tau_stall, self._w_nl, self._inv_j
        w_l += dt * ij * (ts * (e_l - w_l / wn) - tau_l)
        w_r += dt * ij * (ts * (e_r - w_r / wn) - tau_r)
        slip_l = c.slip + c.slip_per_torque * abs(tau_l)
        slip_r = c.slip + c.slip_per_torque * abs(tau_r)
        if c.slip_per_speed:  # traction lost to vibration (material terrains only)
            slip_l += c.slip_per_speed * abs(w_l)
            slip_r += c.slip_per_speed * abs(w_r)
        slip_l = min(slip_l, 0.9)
        slip_r = min(slip_r, 0.9)
        v_l = self._r * w_l * (1.0 - slip_l)
        v_r = self._r * w_r * (1.0 - slip_r)
        v = 0.5 * (v_l + v_r)
        w = (v_r - v_l) / c.chi_b
        yaw_mid = self.yaw + 0.5 * w * dt
        self.x += v * math.cos(yaw_mid) * dt
        self.y += v * math.sin(yaw_mid) * dt
        self.yaw = math.remainder(self.yaw + w * dt, math.tau)
        self.vdot = (v - self.v) / dt
        self.s_l += v_l * dt
        self.s_r += v_r * dt
        self.w_l, self.w_r, self.v_l, self.v_r, self.v, self.w = w_l, w_r, v_l, v_r, v, w
