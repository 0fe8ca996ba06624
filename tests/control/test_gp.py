"""GP regression: recovery of a known function, variance away from data, ML fit, bad pairs."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import approx_fprime

from vinet_lightning.control.gp import GaussianProcess, GPSettings, _nll_and_grad
from vinet_lightning.control.terrain_gp import TerrainGP
from vinet_lightning.errors import UserError

FAST = GPSettings(restarts=1, max_iter=100, hyperopt_points=200, min_points=30)


def _f(x: np.ndarray) -> np.ndarray:
    return np.sin(3.0 * x[:, 0]) + 0.5 * x[:, 1] ** 2


@pytest.fixture(scope="module")
def data():
    rng = np.random.default_rng(0)
    x = rng.uniform(-1.0, 1.0, (250, 2))
    y = _f(x) + 0.05 * rng.normal(size=len(x))
    return x, y


@pytest.fixture(scope="module")
def gp(data):
    return GaussianProcess.fit(*data, FAST)


def test_recovers_known_function(gp):
    xq = np.random.default_rng(1).uniform(-0.9, 0.9, (200, 2))
    mean, var = gp.predict(xq)
    assert np.sqrt(np.mean((mean - _f(xq)) ** 2)) < 0.03
    # the noise the data was made with (σ = 0.05) is found by the marginal likelihood
    assert 0.03**2 < gp.noise_var < 0.08**2
    assert (var >= 0).all() and var.max() < 0.01


def test_variance_grows_away_from_data(gp):
    near = gp.predict(np.array([[0.0, 0.0]]))[1][0]
    mid = gp.predict(np.array([[1.6, 0.0]]))[1][0]
    far = gp.predict(np.array([[8.0, 8.0]]))
    assert near < mid < far[1][0]
    # far from all data the GP returns its prior: mean → constant, variance → σ_f²
    assert far[1][0] == pytest.approx(gp.signal_var, rel=1e-3)
    assert far[0][0] == pytest.approx(gp.mean, abs=1e-3)
    noisy = gp.predict(np.array([[0.0, 0.0]]), include_noise=True)[1][0]
    assert noisy == pytest.approx(near + gp.noise_var)


def test_gradient_matches_finite_differences(data):
    x, y = data[0][:40], data[1][:40] - data[1][:40].mean()
    d2 = (x[:, None, :] - x[None, :, :]) ** 2
    theta = np.log([0.4, 0.8, 0.7, 0.01])
    analytic = _nll_and_grad(theta, d2, y)[1]
    numeric = approx_fprime(theta, lambda t: _nll_and_grad(t, d2, y)[0], 1e-6)
    np.testing.assert_allclose(analytic, numeric, rtol=1e-4, atol=1e-4)


def test_marginal_likelihood_at_least_sklearns(data):
    from sklearn.gaussian_process import GaussianProcessRegressor
    from sklearn.gaussian_process.kernels import RBF, ConstantKernel, WhiteKernel

    x, y = data[0][:150], data[1][:150]
    ours = GaussianProcess.fit(x, y, GPSettings(restarts=2, hyperopt_points=150))
    kernel = ConstantKernel(1.0) * RBF([1.0, 1.0]) + WhiteKernel(0.01)
    sk = GaussianProcessRegressor(kernel, n_restarts_optimizer=2, random_state=0)
    sk.fit(x, y - y.mean())
    assert ours.log_marginal_likelihood() >= sk.log_marginal_likelihood_value_ - 0.5


def test_bad_pairs_raise_one_clear_error(data):
    x, y = data
    with pytest.raises(UserError, match=r"only 10 pairs, at least 30"):
        GaussianProcess.fit(x[:10], y[:10], FAST, what="mulch, left PWM")
    xc = x.copy()
    xc[:, 1] = 0.25
    with pytest.raises(UserError, match="input column 1 is constant"):
        GaussianProcess.fit(xc, y, FAST)
    xn = x.copy()
    xn[7, 0] = np.nan
    with pytest.raises(UserError, match=r"NaN/inf \(first at row 7\)"):
        GaussianProcess.fit(xn, y, FAST)
    with pytest.raises(UserError, match="target is constant"):
        GaussianProcess.fit(x, np.full(len(x), 0.3), FAST)
    with pytest.raises(UserError, match="distinct inputs"):
        GaussianProcess.fit(np.repeat(x[:5], 10, axis=0), np.repeat(y[:5], 10), FAST)


def test_terrain_gp_save_load_round_trip(tmp_path, data):
    x, y = data
    pwm = np.stack([y, -y], 1) * 0.3
    tgp = TerrainGP.fit("concrete", x, pwm, FAST)
    tgp.save(tmp_path / "b")
    assert sorted(p.name for p in (tmp_path / "b").iterdir()) == ["gp.json", "gp.npz"]
    back = TerrainGP.load(tmp_path / "b")
    xq = np.random.default_rng(3).uniform(-1, 1, (20, 2))
    for a, b in zip(tgp.predict(xq), back.predict(xq)):
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-12)
    left, right = tgp.pwm(np.array([0.2, 0.1]))
    assert -1.0 <= left <= 1.0 and -1.0 <= right <= 1.0
    with pytest.raises(UserError, match="missing"):
        TerrainGP.load(tmp_path / "nothing")
