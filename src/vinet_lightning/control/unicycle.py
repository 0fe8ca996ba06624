"""The unicycle model of eq. (5) and its explicit-Euler discretisation used by eq. (4)."""

from __future__ import annotations

import numpy as np

__all__ = ["euler_step", "euler_step_casadi", "rollout"]


def euler_step(x: np.ndarray, u: np.ndarray, ts: float) -> np.ndarray:
    """x(i+1) = x(i) + f(x(i), u(i))·T_s with f of eq. (5); x = [x, y, θ], u = [v, ω]."""
    x = np.asarray(x, dtype=float)
    v, w = float(u[0]), float(u[1])
    return x + ts * np.array([v * np.cos(x[2]), v * np.sin(x[2]), w])


def euler_step_casadi(x, u, ts: float):
    """The same step as a casadi expression (SX or MX); used inside the NMPC of eq. (4)."""
    import casadi as ca

    return x + ts * ca.vertcat(u[0] * ca.cos(x[2]), u[0] * ca.sin(x[2]), u[1])


def rollout(x0: np.ndarray, us: np.ndarray, ts: float) -> np.ndarray:
    """States (N+1, 3) from x0 under inputs us (N, 2): the NMPC's prediction, in numpy."""
    xs = [np.asarray(x0, dtype=float)]
    for u in np.asarray(us, dtype=float):
        xs.append(euler_step(xs[-1], u, ts))
    return np.stack(xs)
