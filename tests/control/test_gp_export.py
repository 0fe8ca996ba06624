"""The TorchScript and casadi GP predictors match numpy (float32 mean by default, variance
optional); casadi Function.save/load round trip."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from vinet_lightning.control.gp import GPSettings
from vinet_lightning.control.gp_export import (
    MEAN_TOL_F32,
    casadi_gp_function,
    export_torchscript,
    torch_gp_module,
)
from vinet_lightning.control.terrain_gp import TerrainGP
from vinet_lightning.errors import UserError


@pytest.fixture(scope="module")
def tgp():
    rng = np.random.default_rng(0)
    u = np.stack([rng.uniform(-0.4, 0.4, 120), rng.uniform(-1.2, 1.2, 120)], 1)
    pwm = np.stack([u[:, 0] - 0.2 * u[:, 1], u[:, 0] + 0.2 * u[:, 1]], 1) * 1.4
    pwm += 0.01 * rng.normal(size=pwm.shape)
    return TerrainGP.fit("soil", u, pwm, GPSettings(restarts=0, hyperopt_points=120))


def test_torchscript_matches_numpy(tgp, tmp_path):
    torch.set_num_threads(1)
    uq = np.random.default_rng(1).uniform(-1.0, 1.0, (50, 2))
    mean, var = tgp.predict(uq)
    module = torch_gp_module(tgp, "exact", dtype="float64")
    tm, tv = module(torch.as_tensor(uq))
    np.testing.assert_allclose(tm.numpy(), mean, atol=1e-10)
    np.testing.assert_allclose(tv.numpy(), var, atol=1e-10)
    mean_only = torch_gp_module(tgp, "none", dtype="float64")
    mm, mv = mean_only(torch.as_tensor(uq, dtype=torch.float32))  # float32 input is promoted
    np.testing.assert_allclose(mm.numpy(), mean, atol=1e-6)
    assert not mv.any()


def test_an_ill_conditioned_gp_falls_back_to_float64_and_says_so(tgp, tmp_path):
    # this GP's weights reach ±360 (near-noise-free linear data): float32 loses 1e-2 PWM
    figs = export_torchscript(tgp, tmp_path / "gp.pt")
    assert figs["dtype"] == "float64" and figs["float32_mean_max_abs_diff"] > MEAN_TOL_F32
    assert figs["mean_max_abs_diff"] <= figs["mean_tolerance"] == 1e-9
    lm, _ = torch.jit.load(str(tmp_path / "gp.pt"))(torch.zeros(1, 2))
    np.testing.assert_allclose(lm.numpy(), tgp.predict(np.zeros((1, 2)))[0], atol=1e-9)


def test_lean_float32_mean_and_optional_variances(tmp_path):
    """A GP fitted on noisy pairs: float32 mean within 1e-4 PWM, the mean-only file a fraction of
    the one with the exact variance; low-rank variance within its tolerance.

    The float32 error grows with the weights α = K⁻¹y, i.e. as the noise shrinks: at noise 0.03
    it is 1.0-1.2e-4 (seeds 3, 4; the last bits differ between CPUs, so this test sat on the
    tolerance and failed on some), at 0.1 it is 4.1-5.3e-5 (2026-12-17, AMD EPYC); the
    ill-conditioned case and its float64 fallback are the test above."""
    rng = np.random.default_rng(3)
    u = np.stack([rng.uniform(-0.5, 0.5, 400), rng.uniform(-1.5, 1.5, 400)], 1)
    pwm = np.stack([np.tanh(2 * u[:, 0] - 0.4 * u[:, 1]), np.tanh(2 * u[:, 0] + 0.4 * u[:, 1])], 1)
    pwm += 0.1 * rng.normal(size=pwm.shape)
    gp = TerrainGP.fit("mulch", u, pwm, GPSettings(restarts=0, hyperopt_points=200))
    sizes, figs = {}, {}
    for v in ("none", "exact", "lowrank"):
        figs[v] = export_torchscript(gp, tmp_path / f"{v}.pt", v, rank=128)
        sizes[v] = (tmp_path / f"{v}.pt").stat().st_size
        assert figs[v]["dtype"] == "float32", v
        assert figs[v]["mean_max_abs_diff"] <= MEAN_TOL_F32, v
    assert figs["exact"]["variance_max_rel_diff"] <= figs["exact"]["variance_tolerance_rel"]
    assert figs["lowrank"]["variance_max_rel_diff"] <= figs["lowrank"]["variance_tolerance_rel"]
    assert figs["lowrank"]["rank"] == 128 and "variance_max_rel_diff" not in figs["none"]
    assert sizes["none"] * 20 < sizes["exact"] and sizes["lowrank"] < sizes["exact"]
    uq = rng.uniform(-0.4, 0.4, (9, 2))
    m, v = torch.jit.load(str(tmp_path / "lowrank.pt"))(torch.as_tensor(uq))
    assert m.dtype == torch.float32
    want_m, want_v = gp.predict(uq)
    np.testing.assert_allclose(m.double().numpy(), want_m, atol=MEAN_TOL_F32)
    np.testing.assert_allclose(v.double().numpy(), want_v, atol=1e-2 * gp.left.signal_var)
    with pytest.raises(UserError, match="GP variance 'full'"):
        torch_gp_module(gp, "full")


def test_casadi_function_matches_and_round_trips(tgp, tmp_path):
    import casadi as ca

    fn = casadi_gp_function(tgp)
    uq = np.random.default_rng(2).uniform(-0.5, 0.5, (10, 2))
    mean, _ = tgp.predict(uq)
    got = np.array([np.asarray(fn(u)).ravel() for u in uq])
    np.testing.assert_allclose(got, mean, atol=1e-10)
    fn.save(str(tmp_path / "gp.casadi"))
    back = ca.Function.load(str(tmp_path / "gp.casadi"))
    np.testing.assert_allclose(np.asarray(back(uq[0])).ravel(), mean[0], atol=1e-12)
    # differentiable, so an NMPC could optimise through it
    jac = ca.Function("j", [fn.mx_in(0)], [ca.jacobian(fn(fn.mx_in(0)), fn.mx_in(0))])
    assert np.isfinite(np.asarray(jac(uq[0]))).all()
