"""The compiled NMPC (casadi-generated C, DAQP) answers as the portable solver does."""

from __future__ import annotations

import numpy as np
import pytest

from vinet_lightning.control.nmpc import NMPC, NMPCSettings
from vinet_lightning.control.nmpc_compiled import compile_solver, find_compiler, load_compiled
from vinet_lightning.control.reference import ReferenceSpec, make_reference
from vinet_lightning.control.unicycle import euler_step
from vinet_lightning.errors import UserError

pytestmark = pytest.mark.skipif(find_compiler() is None, reason="no C compiler (cc) here")


def test_compiled_matches_the_portable_solver_in_closed_loop(tmp_path, monkeypatch):
    monkeypatch.setenv("VINET_NMPC_CACHE", str(tmp_path / "cache"))
    s = NMPCSettings(horizon=6, time_budget_s=10.0)  # a short horizon: a quick compile
    cs = compile_solver(s, tmp_path / "out")
    assert cs.library.is_file() and cs.describe()["qpsol"] == "daqp"
    portable = NMPC(s).setup()
    compiled = NMPC(s).setup().use_compiled(load_compiled(cs.library))
    assert compiled.compiled and not portable.compiled
    ref = make_reference(ReferenceSpec("circle", speed=0.3, radius=0.8, loops=0.25))
    x = np.array([0.0, 0.08, 0.1])
    worst = 0.0
    for k in range(40):
        tt = (k + 1 + np.arange(s.horizon)) * s.ts
        a = portable.step(x, ref.states(tt), ref.inputs(tt))
        b = compiled.step(x, ref.states(tt), ref.inputs(tt))
        assert a.status == b.status == "ok"
        worst = max(worst, float(np.abs(a.plan - b.plan).max()))
        x = euler_step(x, a.u, s.ts)
    assert worst <= 1e-6
    # a second compile of the same problem comes from the cache, byte-identical
    again = compile_solver(s, tmp_path / "again")
    assert again.library.read_bytes() == cs.library.read_bytes()


def test_a_library_that_does_not_load_is_one_clear_error(tmp_path):
    bad = tmp_path / "nmpc_compiled.so"
    bad.write_bytes(b"not a shared library")
    with pytest.raises(UserError, match="the compiled NMPC cannot be loaded here"):
        load_compiled(bad)
    with pytest.raises(UserError, match="no C compiler 'no-such-cc'"):
        compile_solver(NMPCSettings(horizon=3), tmp_path, cc="no-such-cc")
