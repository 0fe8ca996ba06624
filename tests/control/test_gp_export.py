"""The TorchScript and casadi GP predictors match numpy; casadi Function.save/load round trip."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from vinet_lightning.control.gp import GPSettings
from vinet_lightning.control.gp_export import (
    casadi_gp_function,
    export_torchscript,
    torch_gp_module,
)
from vinet_lightning.control.terrain_gp import TerrainGP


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
    module = torch_gp_module(tgp)
    tm, tv = module(torch.as_tensor(uq))
    np.testing.assert_allclose(tm.numpy(), mean, atol=1e-10)
    np.testing.assert_allclose(tv.numpy(), var, atol=1e-10)
    path = export_torchscript(tgp, tmp_path / "gp.pt")
    loaded = torch.jit.load(str(path))
    lm, _lv = loaded(torch.as_tensor(uq, dtype=torch.float32))  # float32 input is promoted
    np.testing.assert_allclose(lm.numpy(), mean, atol=1e-6)
    mean_only = torch_gp_module(tgp, with_variance=False)
    mm, mv = mean_only(torch.as_tensor(uq))
    np.testing.assert_allclose(mm.numpy(), mean, atol=1e-10)
    assert not mv.any()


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
