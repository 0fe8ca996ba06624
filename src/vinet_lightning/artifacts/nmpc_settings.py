"""One terrain's NMPC settings (eq. (4)): what ``conf/control/nmpc.yaml`` sets and a controller
record carries (``nmpc.json`` beside its solver); the control floor builds the solver from them."""

from __future__ import annotations

import dataclasses
from typing import Literal

from vinet_lightning.errors import ConfigError

__all__ = ["NMPCSettings"]


@dataclasses.dataclass
class NMPCSettings:
    """One terrain's tracking controller (defaults and per-terrain values: conf/control/nmpc.yaml)."""

    horizon: int = 20
    """N: prediction steps."""
    ts: float = 0.05
    """T_s (s): prediction step; step() is meant to be called every T_s (the warm start shifts
    the previous plan by one step)."""
    q: tuple[float, float, float] = (20.0, 20.0, 1.0)
    """diag Q on the state error [x, y, θ] − reference."""
    r: tuple[float, float] = (0.5, 0.1)
    """diag R on u − u_ref (u_ref: the reference's feed-forward [v, ω])."""
    rd: tuple[float, float] = (2.0, 0.5)
    """diag R_d on Δu(i|k) = u(i|k) − u(i−1|k) (smooths the command, eq. (4))."""
    u_min: tuple[float, float] = (-0.5, -1.5)
    """Lower bounds of u = [v (m/s), ω (rad/s)]."""
    u_max: tuple[float, float] = (0.5, 1.5)
    """Upper bounds of u."""
    du_max: tuple[float, float] = (1.0, 4.0)
    """Bounds of |Δu| per second ([m/s², rad/s²]); per step they are du_max·T_s."""
    solver: Literal["sqpmethod", "ipopt"] = "sqpmethod"
    """casadi nlpsol plugin."""
    qpsol: str = "qpoases"
    """QP solver of sqpmethod: qpoases (default) or qrqp (convex QPs only: sqpmethod hands it
    the Lagrangian Hessian with its negative eigenvalues reflected, see :data:`CONVEXIFY`)."""
    max_iter: int = 20
    """SQP (or ipopt) iterations per step."""
    time_budget_s: float = 0.025
    """A solve that takes longer is a fault: its result arrives too late to be applied."""
    max_shift_steps: int = 5
    """Consecutive faults bridged with the shifted previous plan before the safe stop."""

    def __post_init__(self) -> None:
        if self.horizon < 2 or not self.ts > 0:
            raise ConfigError("horizon must be ≥ 2 and ts > 0")
        if any(a >= b for a, b in zip(self.u_min, self.u_max)):
            raise ConfigError("u_min must be below u_max in both inputs")
        if any(not d > 0 for d in self.du_max):
            raise ConfigError("du_max must be > 0")
        if any(w < 0 for w in (*self.q, *self.r, *self.rd)):
            raise ConfigError("weights q, r, rd must be ≥ 0")

    def structure_key(self) -> tuple:
        """What the compiled solver depends on (weights and bounds are runtime parameters)."""
        return (self.horizon, self.ts, self.solver, self.qpsol, self.max_iter)
