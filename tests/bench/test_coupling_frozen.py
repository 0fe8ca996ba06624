"""bench/bench_coupling_frozen.py: the predictions' verdicts from hand-made results, and the
heads' regularisation chosen on validation data."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]


def _bench():
    sys.path.insert(0, str(ROOT / "bench"))
    spec = importlib.util.spec_from_file_location(
        "bcf", ROOT / "bench" / "bench_coupling_frozen.py"
    )
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _cell(imu: float, image: float, fusion: float) -> dict:
    return {m: {"acc_unknown": a} for m, a in (("imu", imu), ("image", image), ("fusion", fusion))}


def _dataset(gains, imu=0.5):
    seeds = {str(i): _cell(imu, 0.4, imu + g) for i, g in enumerate(gains)}
    g = np.asarray(gains)
    return {
        **seeds,
        "gain": {
            "values": gains,
            "mean": float(g.mean()),
            "ci95": 4.303 * float(g.std(ddof=1)) / 3**0.5,
        },
    }


def test_prediction_verdicts():
    bcf = _bench()
    res = {
        "paper_rho0": _dataset([0.01, -0.01, 0.0]),
        "paper_rho0.5": _dataset([0.05, 0.06, 0.07]),
        "paper_rho1": _dataset([0.10, 0.12, 0.11]),
    }
    text = "\n".join(bcf._predictions(res))
    assert (
        "P1 (|G| < 0.05 under permuted and at rho 0): confirmed for rho 0; the rest not run" in text
    )
    assert "P2 (G(1) > G(0.5) > G(0)): confirmed" in text
    assert "P4 (IMU the same in every condition of a catalog): confirmed" in text
    res["paper_rho0"] = _dataset([0.2, 0.21, 0.19], imu=0.3)  # a gain at rho 0; the IMU moved
    text = "\n".join(bcf._predictions(res))
    assert "P1 (|G| < 0.05 under permuted and at rho 0): refuted" in text
    assert "P2 (G(1) > G(0.5) > G(0)): refuted" in text
    assert "P4 (IMU the same in every condition of a catalog): refuted" in text


def test_head_regularisation_is_chosen_on_validation():
    bcf = _bench()
    rng = np.random.default_rng(0)
    x = rng.normal(size=(60, 5))
    y = (x[:, 0] > 0).astype(int)
    acc, c, head = bcf._fit_head(x[:40], y[:40], x[40:], y[40:])
    assert c in bcf.C_GRID
    assert acc == float(np.mean(head.predict(x[40:]) == y[40:])) and acc > 0.8
