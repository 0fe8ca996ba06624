"""The compiled NMPC (casadi-generated C, DAQP) answers as the portable solver does."""

from __future__ import annotations

import math
import shutil
import subprocess

import casadi as ca
import numpy as np
import pytest

from vinet_lightning.control.nmpc import (
    CONVEX_OPTIONS,
    NMPC,
    NMPCSettings,
    build_nlp,
    make_solver,
    quiet_stdout,
)
from vinet_lightning.control.nmpc_compiled import (
    NotConverged,
    compile_solver,
    find_compiler,
    load_compiled,
)
from vinet_lightning.control.reference import ReferenceSpec, make_reference
from vinet_lightning.control.unicycle import euler_step
from vinet_lightning.errors import UserError

pytestmark = pytest.mark.skipif(find_compiler() is None, reason="no C compiler (cc) here")

SHORT = NMPCSettings(horizon=6, time_budget_s=10.0)  # a short horizon: a quick compile
#: sqpmethod + DAQP that reports a failure instead of raising, and prints nothing
DAQP_QUIET = {
    "qpsol": "daqp",
    "qpsol_options": {"error_on_fail": False},
    "error_on_fail": False,
    "print_time": False,
    "print_header": False,
    "print_iteration": False,
    "print_status": False,
}


@pytest.fixture(scope="module")
def compiled(tmp_path_factory):
    """The short-horizon problem compiled once for the module (its own cache)."""
    root = tmp_path_factory.mktemp("nmpc")
    mp = pytest.MonkeyPatch()
    mp.setenv("VINET_NMPC_CACHE", str(root / "cache"))
    try:
        yield compile_solver(SHORT, root / "out")
    finally:
        mp.undo()


def line_problem(off: tuple[float, float], heading: float, s: NMPCSettings = SHORT):
    """The robot at the origin heading +x at 0.3 m/s, the reference a line through ``off`` at
    ``heading``: far off and turned away, where eq. (4)'s exact Hessian is indefinite."""
    n = s.horizon
    tt = (1 + np.arange(n)) * s.ts
    x_ref = np.column_stack(
        [
            off[0] + 0.4 * tt * math.cos(heading),
            off[1] + 0.4 * tt * math.sin(heading),
            np.full(n, heading),
        ]
    )
    return np.zeros(3), x_ref, np.tile([0.4, 0.0], (n, 1)), np.array([0.3, 0.0])


def solver_args(nmpc: NMPC, x0, x_ref, u_ref, u_prev) -> dict:
    """nlpsol arguments of nmpc.step for this problem (warm start: u_prev held)."""
    n = nmpc.settings.horizon
    p = np.concatenate([x0, u_prev, x_ref.ravel(), u_ref.ravel(), nmpc._weights])
    return dict(
        x0=np.tile(u_prev, n), p=p, lbx=nmpc._lbx, ubx=nmpc._ubx, lbg=-nmpc._dub, ubg=nmpc._dub
    )


def test_compiled_matches_the_portable_solver_in_closed_loop(compiled, tmp_path):
    assert compiled.library.is_file() and compiled.describe()["qpsol"] == "daqp"
    portable = NMPC(SHORT).setup()
    comp = NMPC(SHORT).setup().use_compiled(load_compiled(compiled.library))
    assert comp.compiled and not portable.compiled
    ref = make_reference(ReferenceSpec("circle", speed=0.3, radius=0.8, loops=0.25))
    x = np.array([0.0, 0.08, 0.1])
    worst = 0.0
    for k in range(40):
        tt = (k + 1 + np.arange(SHORT.horizon)) * SHORT.ts
        a = portable.step(x, ref.states(tt), ref.inputs(tt))
        b = comp.step(x, ref.states(tt), ref.inputs(tt))
        assert a.status == b.status == "ok"
        worst = max(worst, float(np.abs(a.plan - b.plan).max()))
        x = euler_step(x, a.u, SHORT.ts)
    assert worst <= 1e-6
    assert comp.faults.compiled_fallback == 0  # every step converged in the compiled solver
    # a second compile of the same problem comes from the cache, byte-identical
    again = compile_solver(SHORT, tmp_path / "again")
    assert again.library.read_bytes() == compiled.library.read_bytes()


# (off, heading) of two reproducers: 1) DAQP on the exact Hessian fails, 2) without
# min_step_size 0 the convexified solve stopped on a vanishing step with blended multipliers
# (found by a search over offsets and headings with SHORT's settings; casadi 3.8.2)
INDEFINITE = ((0.32, -2.6), -2.88)
VANISHING_STEP = ((0.27, -0.46), -2.88)


def test_the_cause_an_indefinite_hessian_daqp_cannot_solve(compiled):
    """The reproducer of issue 20's 270 failures: at the warm start the Lagrangian Hessian
    has a negative eigenvalue; sqpmethod + DAQP on it (no convexification: the compiled
    library's first solver) stops after one iteration at the warm start, unconverged;
    convexified (make_solver's default for DAQP) it converges to qpOASES' solution, and so does
    the compiled library (its second, convexified solver)."""
    nlp = build_nlp(SHORT)
    portable = NMPC(SHORT).setup()
    kw = solver_args(portable, *line_problem(*INDEFINITE))
    x, p = ca.SX.sym("x", 2 * SHORT.horizon), ca.SX.sym("p", kw["p"].size)
    f, _ = nlp(x, p)  # g (the Δu) is linear: the Lagrangian's Hessian is f's
    hess = ca.Function("h", [x, p], [ca.hessian(f, x)[0]])
    assert np.linalg.eigvalsh(np.array(hess(kw["x0"], kw["p"]))).min() < -0.01

    with quiet_stdout():
        plain = ca.nlpsol("plain", "sqpmethod", nlp, DAQP_QUIET)
    plain(**kw)
    st = plain.stats()
    assert not st["success"] and st["iter_count"] <= 2
    assert st["return_status"] == "Search_Direction_Becomes_Too_Small"

    want = np.array(portable._solver(**kw)["x"]).ravel()
    assert portable._solver.stats()["success"]
    fixed = make_solver(nlp, SHORT, qpsol="daqp")
    got = np.array(fixed(**kw)["x"]).ravel()
    assert fixed.stats()["success"] and np.abs(got - want).max() <= 1e-6

    comp = load_compiled(compiled.library)
    before = comp.convexified
    res = comp.call([kw["x0"], kw["p"], kw["lbx"], kw["ubx"], kw["lbg"], kw["ubg"], 0, 0])
    assert np.abs(res[0] - want).max() <= 1e-6 and comp.du_inf < 1e-6
    assert comp.convexified == before + 1  # the exact-Hessian solver first, unconverged


def test_no_stop_on_a_vanishing_step():
    """Convexified, this problem is solved in one step; the next, tiny one fails the line
    search on rounding and (with sqpmethod's default min_step_size) ended the solve with the
    exact plan but blended multipliers, i.e. unconverged. min_step_size 0 converges."""
    nlp = build_nlp(SHORT)
    kw = solver_args(NMPC(SHORT).setup(), *line_problem(*VANISHING_STEP))
    with quiet_stdout():
        stops = ca.nlpsol(
            "a", "sqpmethod", nlp, {**DAQP_QUIET, "convexify_strategy": "eigen-reflect"}
        )
        goes_on = ca.nlpsol("b", "sqpmethod", nlp, {**DAQP_QUIET, **CONVEX_OPTIONS})
    stops(**kw)
    assert stops.stats()["return_status"] == "Search_Direction_Becomes_Too_Small"
    goes_on(**kw)
    assert goes_on.stats()["success"]


def test_enough_eigenvalue_iterations_at_the_default_horizon():
    """At N = 20 the convexification needs more implicit-QR sweeps than casadi's default
    max_iter_eig (200): with it, sqpmethod + DAQP stops at the warm start before its first QP on
    the deploy check's kind of problem (off a gently curving reference, u_prev 0); with
    make_solver's limit it converges to qpOASES' plan."""
    s = NMPCSettings(time_budget_s=10.0)
    n, v, w = s.horizon, 0.25, 0.375
    th = w * s.ts * np.arange(1, n + 1)
    x_ref = np.stack([v / w * np.sin(th), v / w * (1 - np.cos(th)), th], 1)
    portable = NMPC(s).setup()
    kw = solver_args(
        portable, np.array([0.02, -0.03, 0.05]), x_ref, np.tile([v, w], (n, 1)), np.zeros(2)
    )
    kw["x0"] = np.tile([v, w], n)
    nlp = build_nlp(s)
    opts = {"qpsol": "daqp", "qpsol_options": {"error_on_fail": False}, "error_on_fail": False}
    with quiet_stdout():
        few = ca.nlpsol("few", "sqpmethod", nlp, {**opts, **CONVEX_OPTIONS, "print_time": False})
        stopped = np.array(few(**kw)["x"]).ravel()
    assert np.array_equal(stopped, kw["x0"])  # not one step taken
    want = np.array(portable._solver(**kw)["x"]).ravel()
    assert portable._solver.stats()["success"]
    enough = make_solver(nlp, s, qpsol="daqp")
    got = np.array(enough(**kw)["x"]).ravel()
    assert enough.stats()["success"] and np.abs(got - want).max() <= 1e-6


def test_an_unconverged_compiled_solve_falls_back_to_the_portable_one(tmp_path, monkeypatch):
    """A library whose SQP stops after one iteration: NotConverged, and the NMPC solves that
    step with the portable solver (same answer as the portable NMPC) and counts it."""
    monkeypatch.setenv("VINET_NMPC_CACHE", str(tmp_path / "cache"))
    one = NMPCSettings(horizon=SHORT.horizon, max_iter=1, time_budget_s=10.0)
    lib = compile_solver(one, tmp_path / "one").library
    problem = line_problem(*INDEFINITE)
    x0, x_ref, u_ref, u_prev = problem
    portable = NMPC(SHORT).setup()
    portable.reset(u_prev)
    want = portable.step(x0, x_ref, u_ref)
    comp = NMPC(SHORT).setup().use_compiled(load_compiled(lib))
    comp.reset(u_prev)
    kw = solver_args(comp, *problem)
    with pytest.raises(NotConverged, match="did not converge"):
        comp._compiled.call([kw["x0"], kw["p"], kw["lbx"], kw["ubx"], kw["lbg"], kw["ubg"], 0, 0])
    got = comp.step(x0, x_ref, u_ref)
    assert got.status == want.status == "ok"
    assert comp.faults.compiled_fallback == 1 and comp.faults.solver_failed == 0
    assert np.abs(got.plan - want.plan).max() == 0.0


def test_a_library_that_does_not_load_is_one_clear_error(tmp_path):
    bad = tmp_path / "nmpc_compiled.so"
    bad.write_bytes(b"not a shared library")
    with pytest.raises(UserError, match="the compiled NMPC cannot be loaded here"):
        load_compiled(bad)
    with pytest.raises(UserError, match="no C compiler 'no-such-cc'"):
        compile_solver(NMPCSettings(horizon=3), tmp_path, cc="no-such-cc")


def test_a_library_without_the_convergence_check_is_refused(tmp_path):
    """A library built before the check (it reported unconverged solves as solved): one error
    that says to rebuild. Made here as such a library was: the solver's symbols only."""
    from vinet_lightning.control.nmpc_compiled import _casadi_dirs

    x = ca.SX.sym("x")
    cg = ca.CodeGenerator("nmpc_compiled.c", {"with_header": False})
    cg.add(ca.Function("nmpc", [x], [2 * x]))
    src = tmp_path / cg.generate(str(tmp_path) + "/")
    lib = tmp_path / "old" / "nmpc_compiled.so"
    lib.parent.mkdir()
    inc, _ = _casadi_dirs()
    cc = shutil.which("cc")
    subprocess.run(
        [cc, "-O0", "-fPIC", "-shared", str(src), "-o", str(lib), f"-I{inc}"], check=True
    )
    with pytest.raises(UserError, match=r"without nmpc_kkt and nmpc_cvx.*deploy build"):
        load_compiled(lib)
