"""NMPC of eq. (4) on the unicycle of eq. (5) in casadi: settings → setup() → step(), with faults."""

from __future__ import annotations

import contextlib
import dataclasses
import math
import os
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Literal

import numpy as np

from vinet_lightning.artifacts.nmpc_settings import NMPCSettings
from vinet_lightning.errors import UserError

__all__ = ["NMPC", "FaultCounts", "NMPCSettings", "StepResult"]


@dataclasses.dataclass
class FaultCounts:
    """How often each fault happened (the loop never raises on them)."""

    solver_failed: int = 0
    over_budget: int = 0
    nan_input: int = 0
    shifted: int = 0
    safe_stop: int = 0
    compiled_fallback: int = 0
    """Steps the compiled solver did not converge on, solved by the portable one instead (not
    faults: each still gave a solution)."""

    def total(self) -> int:
        """Faulty steps (each is bridged by `shifted` or `safe_stop`)."""
        return self.shifted + self.safe_stop


@dataclasses.dataclass
class StepResult:
    """One control step: the input to apply and how it was obtained."""

    u: np.ndarray
    status: Literal["ok", "shifted", "safe_stop"]
    solve_time_s: float
    fault: str | None = None
    plan: np.ndarray | None = None  # (N, 2) planned inputs


_SOLVERS: dict[tuple, object] = {}

#: QP solvers that need a positive definite Hessian (qpOASES also takes an indefinite one)
CONVEX_QPSOLS = ("daqp", "qrqp")
#: sqpmethod's ``convexify_strategy`` for them. eq. (4)'s exact Lagrangian Hessian is indefinite
#: where the robot is far from the reference (the unicycle's second derivatives: min eigenvalue
#: -2.4 on the demo's mulch course); DAQP then fails the QP, sqpmethod takes a zero step and
#: stops after one iteration (Search_Direction_Becomes_Too_Small) at the warm start. Reflecting
#: the negative eigenvalues leaves a positive definite Hessian unchanged (the same iterates as
#: qpOASES there) and changes only the path, not the solution, elsewhere.
#: ``regularize`` (a multiple of the identity) slowed every solve past max_iter.
CONVEXIFY = "eigen-reflect"
#: ... and no stop on a vanishing step (sqpmethod's min_step_size, 1e-10 by default): on the
#: convexified path the iterate can reach the solution in one step; the next, tiny step then
#: fails the line search on rounding, which blends the multipliers (dual infeasibility ~1e-3
#: at the exact primal solution) and the small step ended the solve unconverged. Going on lets
#: the multipliers converge (each further step moves them towards the QP's).
CONVEX_OPTIONS = {"convexify_strategy": CONVEXIFY, "min_step_size": 0.0}
#: ... and enough iterations for the Hessian's eigenvalues (casadi's ``max_iter_eig``, 200 by
#: default, counts its implicit QR sweeps): at N = 20 (40 variables) the bundle's stored problem
#: needs about 1,100; with too few the convexification fails and so does the solve, silently
#: (the generated solver returns non-zero before its first QP). An iteration limit, not a cost:
#: the sweeps stop when the eigenvalues have converged.
EIG_ITER_PER_VARIABLE = 100


def convex_options(s: NMPCSettings) -> dict:
    """sqpmethod's options for a convex QP solver (:data:`CONVEX_OPTIONS`, ``max_iter_eig``)."""
    return {**CONVEX_OPTIONS, "max_iter_eig": EIG_ITER_PER_VARIABLE * 2 * s.horizon}


def build_nlp(s: NMPCSettings):
    """eq. (4) as a casadi Function ``(x, p) -> (f, g)``, single shooting over
    U = col{u(0|k)..u(N−1|k)}; saved in bundles with ``Function.save``.

    Parameters p = [x0 (3), u_prev (2), x_ref (3N), u_ref (2N), q (3), r (2), rd (2)], so one
    compiled problem serves every terrain; g = Δu(i|k) for the rate bounds.
    """
    import casadi as ca

    from vinet_lightning.control.unicycle import euler_step_casadi

    n = s.horizon
    uu = ca.SX.sym("U", 2, n)
    p = ca.SX.sym("p", 5 + 5 * n + 7)
    x0, u_prev = p[0:3], p[3:5]
    xref = ca.reshape(p[5 : 5 + 3 * n], 3, n)
    uref = ca.reshape(p[5 + 3 * n : 5 + 5 * n], 2, n)
    w = p[5 + 5 * n :]
    q, r, rd = w[0:3], w[3:5], w[5:7]
    x, cost, g, last = x0, 0, [], u_prev
    for i in range(n):
        u = uu[:, i]
        x = euler_step_casadi(x, u, s.ts)  # eq. (4): x(i+1|k) = x(i|k) + f(x, u)·T_s
        e, eu, du = x - xref[:, i], u - uref[:, i], u - last
        cost += ca.dot(q * e, e) + ca.dot(r * eu, eu) + ca.dot(rd * du, du)
        g.append(du)
        last = u
    return ca.Function("nmpc_nlp", [ca.vec(uu), p], [cost, ca.vertcat(*g)], ["x", "p"], ["f", "g"])


def make_solver(
    nlp,
    s: NMPCSettings,
    qpsol: str | None = None,
    convexify: bool | None = None,
    name: str = "nmpc",
):
    """An nlpsol ``name`` around the eq. (4) Function ``nlp`` with the solver options of ``s``
    (its QP solver replaced by ``qpsol`` when given: ``daqp`` is the one compiled to C for
    bundles); daqp and qrqp get the convexified Hessian (:func:`convex_options`) unless
    ``convexify`` is False.

    The solver is built from the (saved) problem rather than saved itself: casadi 3.8's
    ``Function.load`` of a qpOASES-based solver drops its print options and floods stdout.
    """
    import casadi as ca

    quiet = {"print_time": False, "error_on_fail": False}
    if s.solver == "sqpmethod":
        qpsol = qpsol or s.qpsol
        if convexify is None:
            convexify = qpsol in CONVEX_QPSOLS
        qp_opts = {"error_on_fail": False}
        if qpsol == "qrqp":
            qp_opts.update(print_iter=False, print_header=False)
        elif qpsol == "qpoases":
            qp_opts.update(printLevel="none", sparse=False)
        opts = {
            **quiet,
            **(convex_options(s) if convexify else {}),
            "qpsol": qpsol,
            "qpsol_options": qp_opts,
            "max_iter": s.max_iter,
            "print_header": False,
            "print_iteration": False,
            "print_status": False,
        }
    else:
        opts = {
            **quiet,
            "ipopt": {
                "print_level": 0,
                "sb": "yes",
                "max_iter": s.max_iter,
                "warm_start_init_point": "yes",
            },
        }
    with quiet_stdout():  # qpOASES prints its licence banner on construction
        return ca.nlpsol(name, s.solver, nlp, opts)


@contextlib.contextmanager
def quiet_stdout() -> Iterator[None]:
    """Silence C-level writes to fd 1 (flushing both Python's and C's buffers around it)."""
    import ctypes

    libc = ctypes.CDLL(None)
    sys.stdout.flush()
    libc.fflush(None)
    saved = os.dup(1)
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 1)
        yield
    finally:
        libc.fflush(None)
        os.dup2(saved, 1)
        os.close(saved)
        os.close(devnull)


class NMPC:
    """Receding-horizon tracking; ``setup()`` once, then ``step(x0, x_ref, u_ref)`` every T_s."""

    def __init__(self, settings: NMPCSettings | None = None, name: str = "nmpc") -> None:
        self.settings = settings or NMPCSettings()
        self.name = name
        self.faults = FaultCounts()
        self.solve_times: list[float] = []
        self._solver = None
        self._nlp = None
        self._compiled = None  # a casadi-generated, compiled solver (use_compiled)
        self._plan: np.ndarray | None = None  # (N, 2) last good plan, shifted on each use
        self._plan_age = 0
        self._u_prev = np.zeros(2)

    # -- lifecycle ---------------------------------------------------------------------------
    def setup(self, nlp=None) -> NMPC:
        """Build the solver (cached per problem structure; or around a given, e.g. loaded, eq. (4)
        Function); required before step()."""
        s = self.settings
        expected = 5 + 5 * s.horizon + 7
        if nlp is not None:
            if nlp.size1_in("p") != expected or nlp.size1_in("x") != 2 * s.horizon:
                raise UserError(
                    f"NMPC {self.name}: the saved problem has {nlp.size1_in('p')} parameters, "
                    f"settings with horizon {s.horizon} need {expected}; re-run `nav fit`"
                )
            solver = make_solver(nlp, s)
        else:
            key = s.structure_key()
            if key not in _SOLVERS:
                _SOLVERS[key] = (build_nlp(s), make_solver(build_nlp(s), s))
            nlp, solver = _SOLVERS[key]
        self._nlp = nlp
        self._solver = solver
        n = s.horizon
        ts = s.ts
        self._lbx = np.tile(s.u_min, n)
        self._ubx = np.tile(s.u_max, n)
        self._dub = np.tile(np.asarray(s.du_max) * ts, n)
        self._weights = np.array([*s.q, *s.r, *s.rd], dtype=float)
        # one throw-away solve: casadi allocates its work memory on the first call, which would
        # otherwise make the first real step look like a time-budget fault
        zeros = np.zeros(5 + 5 * n)
        solver(
            x0=np.zeros(2 * n),
            p=np.concatenate([zeros, self._weights]),
            lbx=self._lbx,
            ubx=self._ubx,
            lbg=-self._dub,
            ubg=self._dub,
        )
        return self

    def use_compiled(self, solver) -> NMPC:
        """Solve with ``solver`` (the same eq. (4) problem as casadi-generated C, anything with a
        casadi-style ``call(args)``; see :mod:`~vinet_lightning.control.nmpc_compiled`) instead of the
        interpreted one; ``None`` goes back. A compiled solve that raises RuntimeError (not
        converged, or failed) or whose plan leaves the bounds is solved again by the portable
        solver, from the same warm start, and counted (``faults.compiled_fallback``)."""
        self._require_setup("use_compiled")
        self._compiled = solver
        self._zeros = np.zeros(2 * self.settings.horizon)
        return self

    @property
    def compiled(self) -> bool:
        """Whether step() uses a compiled solver."""
        return self._compiled is not None

    def reset(self, u_prev: np.ndarray | None = None) -> None:
        """Forget the warm start and the fault counters (a new run)."""
        self._plan, self._plan_age = None, 0
        self._u_prev = np.zeros(2) if u_prev is None else np.asarray(u_prev, dtype=float)
        self.faults = FaultCounts()
        self.solve_times = []

    def handover_from(self, other: NMPC) -> None:
        """Continue from another controller's plan and last input (a scheduler switch)."""
        self._plan = None if other._plan is None else other._plan.copy()
        self._plan_age = other._plan_age
        self._u_prev = other._u_prev.copy()

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Serialise the eq. (4) problem with casadi ``Function.save`` (no pickle); the solver
        options are the settings (nmpc.json beside it in a bundle)."""
        self._require_setup("save")
        from vinet_lightning.atomic import atomic_path

        with atomic_path(path) as tmp:
            self._nlp.save(str(tmp))
        return Path(path)

    @classmethod
    def load(cls, path: str | os.PathLike[str], settings: NMPCSettings, name: str = "nmpc") -> NMPC:
        """An NMPC whose solver is read from a ``Function.save`` file; set up and ready."""
        import casadi as ca

        path = Path(path)
        if not path.is_file():
            raise UserError(f"{path}: no saved NMPC problem; re-run `nav fit`")
        return cls(settings, name).setup(ca.Function.load(str(path)))

    # -- control -----------------------------------------------------------------------------
    def step(
        self, x0: np.ndarray, x_ref: np.ndarray, u_ref: np.ndarray | None = None
    ) -> StepResult:
        """Solve eq. (4) for the current state x0 = [x, y, θ] and references (N, 3) / (N, 2).

        x_ref[i] is the reference at t_k + (i+1)·T_s. Never raises on a fault: a failed, late or
        NaN-fed solve applies the shifted previous plan, and after ``max_shift_steps`` of those a
        safe stop (decelerate to zero within the Δu bounds).
        """
        self._require_setup("step")
        s = self.settings
        n = s.horizon
        x0 = np.asarray(x0, dtype=float).reshape(3)
        x_ref = np.asarray(x_ref, dtype=float)
        u_ref = np.zeros((n, 2)) if u_ref is None else np.asarray(u_ref, dtype=float)
        if x_ref.shape != (n, 3) or u_ref.shape != (n, 2):
            raise ValueError(
                f"x_ref must be ({n}, 3) and u_ref ({n}, 2), got {x_ref.shape}, {u_ref.shape}"
            )
        if not (np.isfinite(x0).all() and np.isfinite(x_ref).all() and np.isfinite(u_ref).all()):
            self.faults.nan_input += 1
            return self._fallback("nan_input", 0.0)
        # heading continuity: the reference θ is unwrapped, bring the robot's θ next to it
        x0 = x0.copy()
        x0[2] += 2.0 * math.pi * round((x_ref[0, 2] - x0[2]) / (2.0 * math.pi))
        guess = self._shifted_plan() if self._plan is not None else u_ref.clip(s.u_min, s.u_max)
        p = np.concatenate([x0, self._u_prev, x_ref.ravel(), u_ref.ravel(), self._weights])
        t0 = time.perf_counter()
        sol = None
        if self._compiled is not None:
            z = self._zeros
            try:
                res = self._compiled.call(
                    [guess.ravel(), p, self._lbx, self._ubx, -self._dub, self._dub, z, z]
                )
                x = np.array(res[0], dtype=float)  # a copy: res is the solver's buffer
                if self._feasible(x):
                    sol, ok = {"x": x}, True
            except RuntimeError:  # did not converge (or failed): the portable solve below
                pass
            if sol is None:
                self.faults.compiled_fallback += 1
        if sol is None:
            try:
                sol = self._solver(
                    x0=guess.ravel(),
                    p=p,
                    lbx=self._lbx,
                    ubx=self._ubx,
                    lbg=-self._dub,
                    ubg=self._dub,
                )
                ok = bool(self._solver.stats().get("success", False))
            except RuntimeError:
                sol, ok = None, False
        dt = time.perf_counter() - t0
        self.solve_times.append(dt)
        if not ok:
            self.faults.solver_failed += 1
            return self._fallback("solver_failed", dt)
        if dt > s.time_budget_s:
            self.faults.over_budget += 1
            return self._fallback("over_budget", dt)
        plan = np.asarray(sol["x"]).reshape(n, 2)
        if not np.isfinite(plan).all():
            self.faults.solver_failed += 1
            return self._fallback("solver_failed", dt)
        self._plan, self._plan_age = plan, 0
        self._u_prev = plan[0].copy()
        return StepResult(plan[0].copy(), "ok", dt, None, plan)

    def _feasible(self, x: np.ndarray, tol: float = 1e-6) -> bool:
        """Plan within the input bounds and the Δu bounds (from u_prev)."""
        if not np.isfinite(x).all():
            return False
        du = np.diff(np.concatenate([self._u_prev, x]).reshape(-1, 2), axis=0).ravel()
        return bool(
            np.all(x >= self._lbx - tol)
            and np.all(x <= self._ubx + tol)
            and np.all(np.abs(du) <= self._dub + tol)
        )

    def _shifted_plan(self) -> np.ndarray:
        assert self._plan is not None
        return np.vstack([self._plan[1:], self._plan[-1:]])

    def _fallback(self, fault: str, dt: float) -> StepResult:
        s = self.settings
        if self._plan is not None and self._plan_age < s.max_shift_steps:
            self._plan = self._shifted_plan()
            self._plan_age += 1
            self.faults.shifted += 1
            u = self._plan[0].copy()
            status = "shifted"
        else:
            # safe stop: brake towards zero as fast as the Δu bounds allow
            step = np.asarray(s.du_max) * s.ts
            u = self._u_prev - np.clip(self._u_prev, -step, step)
            self._plan = None
            self.faults.safe_stop += 1
            status = "safe_stop"
        self._u_prev = u.copy()
        return StepResult(u, status, dt, fault, None)

    def _require_setup(self, what: str) -> None:
        if self._solver is None:
            raise RuntimeError(
                f"NMPC {self.name}: {what}() called before setup(); build the controller with "
                "NMPC(settings).setup() (or NMPC.load) first"
            )
