"""GP speed: fit time and per-query prediction (numpy, TorchScript) against scikit-learn's
GaussianProcessRegressor with the same kernel (ARD RBF · constant + white noise) on the same data.

    python bench/bench_control_gp.py                  # pairs from a simulated mulch excitation run
    python bench/bench_control_gp.py --n 600 --duration 80

Per query = one u = [v, ω] as the controller asks each step (batch 1), and a batch of 1,000
(time per query). TorchScript "mean" is the float32 mean-only module bundles ship; "mean_var" is
the float64 module with the exact variance. Prints the figures and ratios; writes
bench/results/bench_control_gp.json (with provenance).
"""

from __future__ import annotations

import sys
import warnings

import numpy as np

import _common as bc

WHATS = (  # ours (numpy, torchscript) against scikit-learn: what each computes
    ("mean_1", "mean_1"),
    ("mean_var_1", "mean_std_1"),
    ("mean_1000", "mean_1000"),
    ("mean_var_1000", "mean_std_1000"),
)


def main(argv: list[str] | None = None) -> int:
    ap = bc.parser(__doc__, bc.RESULTS / "bench_control_gp.json")
    ap.add_argument("--terrain", default="mulch")
    ap.add_argument("--duration", type=float, default=80.0, help="excitation seconds (20 pairs/s)")
    ap.add_argument("--n", type=int, default=600, help="pairs both fits use (all: ours optimises)")
    args = ap.parse_args(argv)

    import torch
    from sklearn.gaussian_process import GaussianProcessRegressor
    from sklearn.gaussian_process.kernels import RBF, ConstantKernel, WhiteKernel

    from vinet_lightning.control.gp import GaussianProcess
    from vinet_lightning.control.gp_export import torch_gp_module
    from vinet_lightning.control.settings import load_gp_settings
    from vinet_lightning.control.terrain_gp import TerrainGP
    from vinet_lightning.nav.fit import excitation_pairs

    torch.set_num_threads(1)
    load0 = bc.loadavg()
    u, pwm = excitation_pairs(args.terrain, args.duration, seed=0)
    rng = np.random.default_rng(0)
    idx = rng.choice(len(u), min(args.n, len(u)), replace=False)
    x, y = u[idx], pwm[idx, 0]
    gs = load_gp_settings()
    gs = type(gs)(**{**gs.__dict__, "hyperopt_points": len(x)})

    ours, fit_ours = bc.timed(GaussianProcess.fit, x, y, gs, what="bench")
    kernel = ConstantKernel(1.0, (1e-4, 1e4)) * RBF([1.0, 1.0], (1e-3, 1e3))
    kernel += WhiteKernel(1e-2, (1e-9, 1e1))
    sk = GaussianProcessRegressor(kernel, n_restarts_optimizer=gs.restarts, random_state=0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        fit_sk = bc.best_of(lambda: sk.fit(x, y - y.mean()), 1)

    # per query: the controller's use (mean, batch 1), and with the variance; then batch 1000
    q1 = u[:1]
    qb = u[rng.choice(len(u), 1000)]
    tgp = TerrainGP(args.terrain, ours, ours)  # left twice: the module's cost per GP is the same
    mod = torch_gp_module(tgp, "exact", dtype="float64")  # mean + exact variance, float64
    mod_mean = torch_gp_module(tgp, "none")  # what bundles ship: the float32 mean only
    tb = torch.as_tensor(qb)
    with torch.inference_mode():
        mt = mod(tb)[0][:, 0].numpy()
        mt32 = mod_mean(tb)[0][:, 0].double().numpy()
    mn = ours.predict(qb, return_var=False)[0]
    ms = sk.predict(qb) + y.mean()
    impls = {  # name: mean, mean + variance (sklearn: std), the query's type, GPs per call
        "numpy": (lambda q: ours.predict(q, return_var=False), ours.predict, np.asarray, 1),
        "torchscript": (mod_mean, mod, torch.as_tensor, 2),
        "sklearn": (sk.predict, lambda q: sk.predict(q, return_std=True), np.asarray, 1),
    }
    figs, r = {}, 5  # seconds per query: best of r timings of `inner` calls
    with torch.inference_mode():
        for name, (mean, var, as_query, gps) in impls.items():
            var_name = "mean_std" if name == "sklearn" else "mean_var"
            for n, q, inner, inner_var in ((1, q1, 200, 200), (1000, qb, 5, 3)):
                qa, per = (as_query(q),), gps * n
                figs[f"{name}_mean_{n}"] = bc.best_of(mean, r, inner, qa) / per
                figs[f"{name}_{var_name}_{n}"] = bc.best_of(var, r, inner_var, qa) / per
    us = {k: round(v * 1e6, 3) for k, v in figs.items()}
    ratios = {
        f"sklearn/{impl}_{what}": round(figs[f"sklearn_{sk_what}"] / figs[f"{impl}_{what}"], 2)
        for impl in ("numpy", "torchscript")
        for what, sk_what in WHATS
    }
    out = {
        "terrain": args.terrain,
        "pairs": len(x),
        "restarts": gs.restarts,
        "fit_s": {
            "ours": round(fit_ours, 3),
            "sklearn": round(fit_sk, 3),
            "ratio_sklearn_over_ours": round(fit_sk / fit_ours, 2),
        },
        "log_marginal_likelihood": {
            "ours": round(ours.log_marginal_likelihood(), 3),
            "sklearn": round(float(sk.log_marginal_likelihood_value_), 3),
        },
        "max_abs_mean_diff": {
            "torchscript_vs_numpy": float(np.abs(mt - mn).max()),
            "torchscript_float32_mean_vs_numpy": float(np.abs(mt32 - mn).max()),
            "sklearn_vs_numpy": float(np.abs(ms - mn).max()),
        },
        "per_query_us": us,
        "ratios": ratios,
        "loadavg_before": load0,
        "loadavg_after": bc.loadavg(),
    }
    print(f"GP ({args.terrain}, left PWM), {len(x)} pairs, {gs.restarts} restarts")
    for key in ("fit_s", "log_marginal_likelihood", "max_abs_mean_diff", "per_query_us", "ratios"):
        bc.show(key, out[key])
    bc.write(args.out, out, args=args, seed=0, data=f"excitation {args.terrain}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
