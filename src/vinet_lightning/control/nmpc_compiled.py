"""The eq. (4) NMPC solver as casadi-generated C, compiled to a shared library with the target's
C compiler: the whole SQP method (sqpmethod) with DAQP as its QP solver (casadi generates both;
DAQP's static library and headers ship in the casadi wheel). Weights and bounds stay runtime
parameters, so one library serves every terrain of the same problem structure.

DAQP solves convex QPs only: on an indefinite Lagrangian Hessian (the robot far from the
reference) sqpmethod + DAQP stops unconverged; without a fallback the demo's mulch controller
failed 270 of 1,530 replayed problems. Convexifying every Hessian
(:data:`~vinet_lightning.control.nmpc.CONVEXIFY`, an eigendecomposition per SQP iteration)
costs about six times the solve, so the library holds two solvers: ``nmpc`` (the exact
Hessian, tried first) and ``nmpc_cvx`` (convexified, from the same warm start when the first
does not converge). The generated sqpmethod returns 0 whether it converged or not (no stats in
C), so the library also holds ``nmpc_kkt`` (the Lagrangian gradient's inf-norm, sqpmethod's own
stopping test) and :class:`CompiledNMPCSolver` raises :class:`NotConverged` unless a solution
passes sqpmethod's tests (tol_pr, tol_du 1e-6); the NMPC then solves that step with the
portable solver.

Compiling takes about 10 s (9.8 s wall for the demo's problem on the 2-core dev host,
``bench/bench_nmpc_compile.py`` -> ``bench/results/nmpc_compile.json``); the library is kept in ``$VINET_NMPC_CACHE`` (default
``~/.cache/vinet_lightning/nmpc``) under the sha256 of its source, compiler and flags, so a
rebuild of the same problem copies it. Every use is checked against the portable solver anyway.
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import platform
import shlex
import shutil
import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from vinet_lightning.control.nmpc import (
    CONVEXIFY,
    NMPCSettings,
    build_nlp,
    make_solver,
    quiet_stdout,
)
from vinet_lightning.errors import UserError

__all__ = ["CFLAGS", "CompiledNMPCSolver", "CompiledSolver", "NotConverged", "compile_solver", "find_compiler",
           "host_target", "load_compiled"]  # fmt: skip

#: -O1: within a few percent of -O2 on this problem, at half the compile time
CFLAGS = ("-O1", "-fPIC", "-shared")
FUNCTION = "nmpc_compiled"  # file names
SYMBOL = "nmpc"  # the generated function's name (make_solver's; casadi.external needs it)
KKT = "nmpc_kkt"  # (x, p, lam_x, lam_g) -> inf-norm of the Lagrangian's gradient
CVX = "nmpc_cvx"  # the same solver on the convexified Hessian (the second try)
QPSOL = "daqp"
#: sqpmethod's defaults (tol_pr, tol_du): a compiled solution that misses them did not converge
TOL_PR = TOL_DU = 1e-6


class NotConverged(RuntimeError):
    """The compiled solve ended without meeting sqpmethod's convergence tests."""


@dataclass(frozen=True)
class CompiledSolver:
    """A compiled solver and how it was made (for the manifest)."""

    library: Path
    source: Path
    compiler: str
    version: str
    target: str  # the compiler's -dumpmachine, e.g. x86_64-linux-gnu
    flags: tuple[str, ...]

    def describe(self) -> dict[str, object]:
        """What the manifest records."""
        return {
            "function": SYMBOL,
            "qpsol": QPSOL,
            "convexified": CVX,
            "convexify": CONVEXIFY,
            "convergence_check": KKT,
            "compiler": self.compiler,
            "compiler_version": self.version,
            "target": self.target,
            "flags": list(self.flags),
        }


def find_compiler(cc: str | None = None) -> str | None:
    """``cc``, else $CC, else ``cc``: the path of the compiler, or None when there is none."""
    name = cc or os.environ.get("CC") or "cc"
    first = shlex.split(name)[0] if name else ""
    return shutil.which(first) and name


def _casadi_dirs() -> tuple[Path, Path]:
    import casadi

    root = Path(casadi.__file__).parent
    return root / "include", root


def compile_solver(settings: NMPCSettings, out_dir: Path, cc: str | None = None) -> CompiledSolver:
    """Generate the solver's C into ``out_dir`` and compile it; UserError naming the compiler
    and its first error lines when that fails."""
    compiler = find_compiler(cc)
    if compiler is None:
        raise UserError(
            f"no C compiler {cc or os.environ.get('CC') or 'cc'!r} here for the "
            "compiled NMPC; install one (apt install gcc), name it with --cc, or "
            "build with --no-compile-nmpc"
        )
    if settings.solver != "sqpmethod":
        raise UserError(
            f"the compiled NMPC is generated for sqpmethod, not {settings.solver}; "
            "build with --no-compile-nmpc"
        )
    out_dir.mkdir(parents=True, exist_ok=True)
    src = out_dir / f"{FUNCTION}.c"
    lib = out_dir / f"{FUNCTION}.so"
    import casadi as ca

    nlp = build_nlp(settings)
    with quiet_stdout():
        solver = make_solver(nlp, settings, qpsol=QPSOL, convexify=False)
        convexified = make_solver(nlp, settings, qpsol=QPSOL, convexify=True, name=CVX)
    cg = ca.CodeGenerator(f"{FUNCTION}.c", {"with_header": False})
    cg.add(solver)
    cg.add(convexified)
    cg.add(kkt_function(nlp))
    with tempfile.TemporaryDirectory() as td:  # casadi writes into the working directory
        cwd = os.getcwd()
        os.chdir(td)
        try:
            name = cg.generate()
        finally:
            os.chdir(cwd)
        shutil.move(str(Path(td) / name), src)
    inc, libdir = _casadi_dirs()
    version = subprocess.run(
        [*shlex.split(compiler), "--version"], capture_output=True, text=True
    ).stdout.splitlines()[:1]
    target = subprocess.run(
        [*shlex.split(compiler), "-dumpmachine"], capture_output=True, text=True
    ).stdout.strip()
    h = hashlib.sha256(src.read_bytes())
    h.update(repr((compiler, version, target, CFLAGS)).encode())
    cached = _cache_dir() / f"{h.hexdigest()[:32]}.so"
    if cached.is_file():
        shutil.copyfile(cached, lib)
    else:
        cmd = [
            *shlex.split(compiler),
            *CFLAGS,
            str(src),
            "-o",
            str(lib),
            f"-I{inc}",
            f"-L{libdir}",
            "-l:libdaqpstat.a",
            "-lm",
        ]
        run = subprocess.run(cmd, capture_output=True, text=True)
        if run.returncode != 0:
            err = "\n".join(run.stderr.strip().splitlines()[:5])
            raise UserError(
                f"{compiler}: compiling the NMPC solver failed:\n{err}\n(build with "
                "--no-compile-nmpc to ship the portable solver only)"
            )
        try:
            from vinet_lightning.atomic import atomic_path

            cached.parent.mkdir(parents=True, exist_ok=True)
            with atomic_path(cached) as tmp:
                shutil.copyfile(lib, tmp)
        except OSError:
            pass  # a read-only home: no cache, same result
    return CompiledSolver(lib, src, compiler, version[0] if version else "?", target, CFLAGS)


def kkt_function(nlp):
    """``nmpc_kkt(x, p, lam_x, lam_g)``: ||∇f + Jᵀλ_g + λ_x||_∞ of eq. (4), the dual
    infeasibility sqpmethod stops on (computed as its generated loop does)."""
    import casadi as ca

    x = ca.SX.sym("x", nlp.size1_in("x"))
    p = ca.SX.sym("p", nlp.size1_in("p"))
    g_n = nlp.size1_out("g")
    lam_x, lam_g = ca.SX.sym("lam_x", x.numel()), ca.SX.sym("lam_g", g_n)
    f, g = nlp(x, p)
    grad = ca.gradient(f, x) + ca.mtimes(ca.jacobian(g, x).T, lam_g) + lam_x
    return ca.Function(
        KKT, [x, p, lam_x, lam_g], [ca.norm_inf(grad)], ["x", "p", "lam_x", "lam_g"], ["du_inf"]
    )


def _cache_dir() -> Path:
    env = os.environ.get("VINET_NMPC_CACHE")
    return Path(env) if env else Path.home() / ".cache" / "vinet_lightning" / "nmpc"


def host_target() -> str:
    """This machine's architecture (``platform.machine()``), to compare with a library's."""
    return platform.machine()


class _Generated:
    """One casadi-generated function of a loaded library, called on preallocated buffers."""

    def __init__(self, lib, symbol: str, library: Path, cint) -> None:
        dptr = ctypes.POINTER(ctypes.c_double)
        fn = getattr(lib, symbol)
        sizes = [cint() for _ in range(4)]
        getattr(lib, f"{symbol}_work")(*[ctypes.byref(x) for x in sizes])
        n_arg, n_res, n_iw, n_w = (int(x.value) for x in sizes)
        sp_in, sp_out = (
            getattr(lib, f"{symbol}_sparsity_in"),
            getattr(lib, f"{symbol}_sparsity_out"),
        )
        sp_in.restype = sp_out.restype = ctypes.POINTER(cint)

        def numel(sp) -> int:  # dense column vectors: (rows, cols, ...)
            return int(sp[0]) * int(sp[1])

        n_in = int(getattr(lib, f"{symbol}_n_in")())
        n_out = int(getattr(lib, f"{symbol}_n_out")())
        self.ins = [np.zeros(numel(sp_in(i))) for i in range(n_in)]
        self.outs = [np.zeros(numel(sp_out(i))) for i in range(n_out)]
        self._arg = (dptr * max(n_arg, n_in))()
        self._res = (dptr * max(n_res, n_out))()
        self.bind(self.ins, self.outs)
        self._iw = (cint * max(n_iw, 1))()
        self._w = (ctypes.c_double * max(n_w, 1))()
        getattr(lib, f"{symbol}_incref")()
        self._mem = int(getattr(lib, f"{symbol}_checkout")())
        if self._mem < 0:  # the generated code holds one working memory per loaded library
            raise UserError(f"{library}: the compiled NMPC has no free working memory")
        fn.restype = ctypes.c_int
        fn.argtypes = [
            ctypes.POINTER(dptr),
            ctypes.POINTER(dptr),
            ctypes.POINTER(cint),
            ctypes.POINTER(ctypes.c_double),
            ctypes.c_int,
        ]
        self._fn = fn

    def bind(self, ins: list[np.ndarray], outs: list[np.ndarray]) -> None:
        """Point the function's inputs and outputs at these buffers (kept alive by the caller)."""
        dptr = ctypes.POINTER(ctypes.c_double)
        for i, a in enumerate(ins):
            self._arg[i] = a.ctypes.data_as(dptr)
        for i, a in enumerate(outs):
            self._res[i] = a.ctypes.data_as(dptr)
        self._keep = (ins, outs)

    def __call__(self) -> int:
        return int(self._fn(self._arg, self._res, self._iw, self._w, self._mem))


class CompiledNMPCSolver:
    """The generated solver called through ctypes on preallocated buffers: no casadi and no
    numpy-to-DM conversion on the call path (that conversion alone cost more than the solve).

    ``call([x0, p, lbx, ubx, lbg, ubg, lam_x0, lam_g0])`` -> ``[x, f, g, lam_x, lam_g, lam_p]``
    (numpy views of its own buffers, valid until the next call), like a casadi Function's
    ``call``. The exact-Hessian solver first; where it fails or its solution misses
    sqpmethod's convergence tests (the generated loop stops at max_iter or on a vanishing step
    without saying so) the convexified one, from the same warm start (counted in
    ``convexified``); :class:`NotConverged` when that misses them too, RuntimeError when it
    fails (a non-zero return of the C function). ``du_inf`` and ``pr_inf``: the last
    solution's dual and primal infeasibility.
    """

    def __init__(self, library: Path) -> None:
        self.library = Path(library)
        try:
            lib = ctypes.CDLL(str(self.library))
            getattr(lib, SYMBOL)
            int_size = getattr(lib, f"{FUNCTION}_casadi_int_size")()
        except (OSError, AttributeError) as exc:
            raise UserError(
                f"{library}: the compiled NMPC cannot be loaded here ({str(exc).strip()})"
            ) from None
        lacking = [f for f in (KKT, CVX) if not hasattr(lib, f)]
        if lacking:
            raise UserError(
                f"{library}: a compiled NMPC without {' and '.join(lacking)} (its convergence "
                "check and convexified solver), built before they existed (it reports "
                "unconverged solves as solved); rebuild the bundle with `deploy build`"
            )
        cint = {4: ctypes.c_int32, 8: ctypes.c_int64}[int_size]
        self._solve = _Generated(lib, SYMBOL, self.library, cint)
        self._cvx = _Generated(lib, CVX, self.library, cint)
        self._kkt = _Generated(lib, KKT, self.library, cint)
        ins, outs = self._solve.ins, self._solve.outs
        self._cvx.bind(ins, outs)  # the same inputs and outputs
        # the check reads the solver's own buffers: x, p, lam_x, lam_g
        self._du = [np.zeros(1)]
        self._kkt.bind([outs[0], ins[1], outs[3], outs[4]], self._du)
        self._ins, self._outs, self._lib = ins, outs, lib
        self.du_inf = self.pr_inf = float("nan")
        self.convexified = 0  # solves the exact-Hessian solver did not converge on

    def call(self, args) -> list[np.ndarray]:
        """Solve; see the class docstring."""
        for buf, a in zip(self._ins, args):
            buf[:] = np.asarray(a, dtype=float).ravel()
        if self._solve() == 0 and self._converged():
            return self._outs
        self.convexified += 1  # the second try, on the convexified Hessian, same warm start
        if self._cvx() != 0:
            raise RuntimeError(f"{self.library}: the compiled NMPC solve failed")
        if not self._converged():
            raise NotConverged(
                f"{self.library}: the compiled NMPC did not converge (primal infeasibility "
                f"{self.pr_inf:.2e}, dual {self.du_inf:.2e}; tolerances {TOL_PR:g}, {TOL_DU:g})"
            )
        return self._outs

    def _converged(self) -> bool:
        """Whether the solution in the output buffers passes sqpmethod's tests."""
        if self._kkt() != 0:
            raise RuntimeError(f"{self.library}: the compiled NMPC's convergence check failed")
        x, g = self._outs[0], self._outs[2]
        lbx, ubx, lbg, ubg = self._ins[2:6]
        self.du_inf = float(self._du[0][0])
        self.pr_inf = float(
            max(0.0, (lbx - x).max(), (x - ubx).max(), (lbg - g).max(), (g - ubg).max())
        )
        return bool(self.pr_inf < TOL_PR and self.du_inf < TOL_DU)  # NaN fails too


_LOADED: dict[str, CompiledNMPCSolver] = {}


def load_compiled(library: Path) -> CompiledNMPCSolver:
    """The compiled solver, ready to call; UserError when it cannot be loaded here.

    One instance per library content: the dynamic loader hands out the same loaded object for
    the same file (also after a rename, e.g. a bundle published atomically), and its generated
    code has a single working memory, so a second instance would find none.
    """
    try:
        key = hashlib.sha256(Path(library).read_bytes()).hexdigest()
    except OSError as exc:
        raise UserError(f"{library}: the compiled NMPC cannot be read ({exc})") from None
    if key not in _LOADED:
        _LOADED[key] = CompiledNMPCSolver(library)
    return _LOADED[key]
