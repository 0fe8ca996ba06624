"""Exact GP regression with the paper's RBF kernel (eq. (6)), fitted by marginal likelihood."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from scipy.linalg import cho_factor, cho_solve, solve_triangular
from scipy.optimize import minimize

from vinet_lightning.errors import ConfigError, UserError

__all__ = ["GPSettings", "GaussianProcess", "rbf"]

_LOG2PI = math.log(2.0 * math.pi)


@dataclasses.dataclass
class GPSettings:
    """How a GP is fitted (defaults in conf/control/gp.yaml)."""

    restarts: int = 3
    """Extra random starts of L-BFGS besides the data-driven initial guess."""
    max_iter: int = 200
    """L-BFGS iterations per start."""
    hyperopt_points: int = 600
    """Pairs used for the marginal-likelihood optimisation (a random subset: O(n³) per step);
    the posterior then conditions on every pair."""
    min_points: int = 30
    """Fewer pairs than this is an error (a GP on a handful of points only memorises noise)."""
    noise_floor: float = 1e-6
    """Lower bound of σ_n² (keeps K well conditioned)."""
    seed: int = 0
    """Seed of the subset and the restarts."""

    def __post_init__(self) -> None:
        if self.restarts < 0 or self.max_iter < 1 or self.min_points < 3:
            raise ConfigError("restarts must be ≥ 0, max_iter ≥ 1 and min_points ≥ 3")
        if self.hyperopt_points < self.min_points:
            raise ConfigError("hyperopt_points must be ≥ min_points")


def rbf(a: np.ndarray, b: np.ndarray, length_scales: np.ndarray, signal_var: float) -> np.ndarray:
    """σ_f² exp(-½ (a-b)ᵀ L⁻² (a-b)) for all rows of a (m, d) and b (n, d) → (m, n)."""
    sa, sb = a / length_scales, b / length_scales
    d2 = (sa * sa).sum(1)[:, None] + (sb * sb).sum(1)[None, :] - 2.0 * sa @ sb.T
    return signal_var * np.exp(-0.5 * np.maximum(d2, 0.0))


def _check_pairs(x: np.ndarray, y: np.ndarray, min_points: int, what: str) -> None:
    """Raise one UserError for pairs a GP cannot be fitted on (too few, NaN, constant)."""
    if x.ndim != 2 or y.ndim != 1 or len(x) != len(y):
        raise UserError(f"{what}: inputs must be (n, d) and targets (n,), got {x.shape}, {y.shape}")
    bad = ~(np.isfinite(x).all(1) & np.isfinite(y))
    if bad.any():
        raise UserError(
            f"{what}: {int(bad.sum())} pair(s) contain NaN/inf (first at row {int(np.argmax(bad))});"
            " drop them before fitting"
        )
    if len(x) < min_points:
        raise UserError(
            f"{what}: only {len(x)} pairs, at least {min_points} are needed to fit a GP; "
            "record a longer excitation log for this terrain"
        )
    std = x.std(0)
    for j, s in enumerate(std):
        if not s > 1e-9:
            raise UserError(
                f"{what}: input column {j} is constant ({x[0, j]:.4g}) over all {len(x)} pairs, "
                "so its length scale cannot be learnt; excite this input (vary v and ω)"
            )
    if len(np.unique(np.round(x, 9), axis=0)) < min_points // 2:
        raise UserError(f"{what}: fewer than {min_points // 2} distinct inputs; excite more inputs")
    if not y.std() > 1e-12:
        raise UserError(f"{what}: the target is constant ({y[0]:.4g}); the log has no excitation")


class GaussianProcess:
    """A zero-mean GP on y − mean(y) with an ARD RBF kernel plus white noise.

    The paper writes the noise term as "+σ_n²" on every entry; it is the usual δ_ij σ_n² (on the
    diagonal), which is what makes σ_n a noise variance.
    """

    def __init__(
        self,
        x: np.ndarray,
        y: np.ndarray,
        length_scales: np.ndarray,
        signal_var: float,
        noise_var: float,
        mean: float | None = None,
    ) -> None:
        self.x = np.ascontiguousarray(x, dtype=float)
        self.y = np.ascontiguousarray(y, dtype=float)
        self.length_scales = np.asarray(length_scales, dtype=float)
        self.signal_var = float(signal_var)
        self.noise_var = float(noise_var)
        self.mean = float(self.y.mean() if mean is None else mean)
        k = rbf(self.x, self.x, self.length_scales, self.signal_var)
        k[np.diag_indices_from(k)] += self.noise_var
        self.chol = np.linalg.cholesky(k)  # lower L, K = L Lᵀ
        self.alpha = cho_solve((self.chol, True), self.y - self.mean)
        # the training inputs pre-scaled by the length scales, and their squared norms: every
        # prediction needs them, and recomputing them dominated the cost of one query
        self._xs = self.x / self.length_scales
        self._xs2 = (self._xs * self._xs).sum(1)

    @property
    def hyperparameters(self) -> dict[str, object]:
        """Length scales, signal variance σ_f², noise variance σ_n² and the constant mean."""
        return {
            "length_scales": self.length_scales.tolist(),
            "signal_var": self.signal_var,
            "noise_var": self.noise_var,
            "mean": self.mean,
        }

    @classmethod
    def fit(
        cls, x: np.ndarray, y: np.ndarray, settings: GPSettings | None = None, what: str = "GP"
    ) -> GaussianProcess:
        """Maximise the log marginal likelihood over (ℓ_1..ℓ_d, σ_f², σ_n²) with L-BFGS-B.

        Analytic gradients; a data-driven start plus ``settings.restarts`` random ones; the best
        optimum wins. ``what`` names the data in error messages (e.g. "mulch, left PWM").
        """
        s = settings or GPSettings()
        x = np.asarray(x, dtype=float)
        y = np.asarray(y, dtype=float)
        _check_pairs(x, y, s.min_points, what)
        rng = np.random.default_rng(s.seed)
        sub = x, y
        if len(x) > s.hyperopt_points:
            idx = rng.choice(len(x), s.hyperopt_points, replace=False)
            sub = x[idx], y[idx]
        xs, ys = sub[0], sub[1] - sub[1].mean()
        d = x.shape[1]
        xstd, yvar = x.std(0), max(float(y.var()), 1e-12)
        theta0 = np.log(np.concatenate([xstd, [yvar, 0.01 * yvar]]))
        lo = np.log(np.concatenate([1e-3 * xstd, [1e-4 * yvar, max(s.noise_floor, 1e-9 * yvar)]]))
        hi = np.log(np.concatenate([1e3 * xstd, [1e3 * yvar, 10.0 * yvar]]))
        starts = [theta0] + [
            np.clip(theta0 + rng.normal(0.0, 1.0, d + 2), lo, hi) for _ in range(s.restarts)
        ]
        diffs2 = (xs[:, None, :] - xs[None, :, :]) ** 2  # (n, n, d), reused by every evaluation
        best = None
        for th in starts:
            res = minimize(
                _nll_and_grad,
                th,
                args=(diffs2, ys),
                jac=True,
                method="L-BFGS-B",
                bounds=list(zip(lo, hi)),
                options={"maxiter": s.max_iter},
            )
            if np.isfinite(res.fun) and (best is None or res.fun < best.fun):
                best = res
        if best is None:
            raise UserError(f"{what}: the marginal likelihood could not be evaluated (K singular)")
        p = np.exp(best.x)
        return cls(x, y, p[:d], p[d], p[d + 1])

    def predict(
        self, xq: np.ndarray, return_var: bool = True, include_noise: bool = False
    ) -> tuple[np.ndarray, np.ndarray | None]:
        """Posterior mean (m,) and variance (m,) of the latent function (plus σ_n² if asked)."""
        xq = np.atleast_2d(np.asarray(xq, dtype=float))
        sq = xq / self.length_scales
        d2 = (sq * sq).sum(1)[:, None] + self._xs2[None, :] - 2.0 * (sq @ self._xs.T)
        ks = self.signal_var * np.exp(-0.5 * np.maximum(d2, 0.0))  # (m, n), = rbf(xq, x)
        mean = self.mean + ks @ self.alpha
        if not return_var:
            return mean, None
        v = solve_triangular(self.chol, ks.T, lower=True)  # (n, m)
        var = np.maximum(self.signal_var - (v * v).sum(0), 0.0)
        return mean, var + self.noise_var if include_noise else var

    def log_marginal_likelihood(self) -> float:
        """log p(y | X, θ) at the fitted hyperparameters (all pairs)."""
        r = self.y - self.mean
        n = len(r)
        return float(-0.5 * r @ self.alpha - np.log(np.diag(self.chol)).sum() - 0.5 * n * _LOG2PI)

    def to_arrays(self) -> dict[str, np.ndarray]:
        """Everything needed to rebuild the GP, as plain float arrays (for npz/safetensors)."""
        return {
            "x": self.x,
            "y": self.y,
            "length_scales": self.length_scales,
            "scalars": np.array([self.signal_var, self.noise_var, self.mean]),
        }

    @classmethod
    def from_arrays(cls, arrays: dict[str, np.ndarray]) -> GaussianProcess:
        """Inverse of :meth:`to_arrays` (the posterior is recomputed, deterministically)."""
        sv, nv, mean = (float(v) for v in arrays["scalars"])
        return cls(arrays["x"], arrays["y"], arrays["length_scales"], sv, nv, mean)


def _nll_and_grad(theta: np.ndarray, diffs2: np.ndarray, y: np.ndarray) -> tuple[float, np.ndarray]:
    """Negative log marginal likelihood and its gradient in log-hyperparameters.

    ∂(-log p)/∂θ_j = ½ tr((K⁻¹ − ααᵀ) ∂K/∂θ_j), with ∂K/∂log ℓ_d = K_f ∘ Δ_d²/ℓ_d²,
    ∂K/∂log σ_f² = K_f and ∂K/∂log σ_n² = σ_n² I.
    """
    d = diffs2.shape[2]
    ls2 = np.exp(2.0 * theta[:d])
    sf2, sn2 = np.exp(theta[d]), np.exp(theta[d + 1])
    n = len(y)
    scaled = diffs2 / ls2  # (n, n, d)
    kf = sf2 * np.exp(-0.5 * scaled.sum(2))
    k = kf.copy()
    k[np.diag_indices(n)] += sn2
    try:
        c, low = cho_factor(k, lower=True, check_finite=False)
    except np.linalg.LinAlgError:
        return 1e25, np.zeros_like(theta)
    alpha = cho_solve((c, low), y, check_finite=False)
    nll = 0.5 * y @ alpha + np.log(np.diag(c)).sum() + 0.5 * n * _LOG2PI
    w = cho_solve((c, low), np.eye(n), check_finite=False) - np.outer(alpha, alpha)
    wk = w * kf
    grad = np.empty_like(theta)
    for j in range(d):
        grad[j] = 0.5 * (wk * scaled[:, :, j]).sum()
    grad[d] = 0.5 * wk.sum()
    grad[d + 1] = 0.5 * sn2 * np.trace(w)
    return float(nll), grad
