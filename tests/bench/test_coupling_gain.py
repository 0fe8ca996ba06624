"""bench/bench_coupling_gain.py on a real Optuna sqlite study with hand-made trials: the gain is
paired by seed, the predictions are judged, and the files are written with provenance."""

from __future__ import annotations

import importlib.util
import json
import sys
from pathlib import Path

import optuna
import pytest
from optuna.distributions import CategoricalDistribution
from optuna.trial import TrialState, create_trial

ROOT = Path(__file__).resolve().parents[2]


def _bench():
    sys.path.insert(0, str(ROOT / "bench"))
    spec = importlib.util.spec_from_file_location("bcg", ROOT / "bench" / "bench_coupling_gain.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _add(study, condition, model, seed, acc, state=TrialState.COMPLETE):
    cell = {"params": {"condition": condition, "model": model}, "seed": seed}
    study.add_trial(
        create_trial(
            state=state,
            value=0.9 if state == TrialState.COMPLETE else None,
            params={"condition": condition, "model": model, "seed": seed},
            distributions={
                "condition": CategoricalDistribution(["paper/rho0", "paper/rho1"]),
                "model": CategoricalDistribution(["imu", "image_pre", "vinet_pre", "vinet"]),
                "seed": CategoricalDistribution([0, 1, 2]),
            },
            user_attrs={
                "cell": json.dumps(cell),
                "metrics": {"test/acc_unknown": acc, "val/acc": 0.9, "test/majority_baseline": 0.5},
            },
        )
    )


def test_gain_is_paired_by_seed_and_predictions_judged(tmp_path, monkeypatch):
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    url = f"sqlite:///{tmp_path / 'optuna.db'}"
    study = optuna.create_study(study_name="coupling", storage=url, direction="maximize")
    # rho 1: VINet pre-trained beats the better branch by 0.10, 0.12, 0.08 (seed by seed)
    for seed, (imu, img, pre, scr) in enumerate(
        [(0.5, 0.6, 0.7, 0.55), (0.62, 0.5, 0.74, 0.6), (0.55, 0.58, 0.66, 0.5)]
    ):
        _add(study, "paper/rho1", "imu", seed, imu)
        _add(study, "paper/rho1", "image_pre", seed, img)
        _add(study, "paper/rho1", "vinet_pre", seed, pre)
        _add(study, "paper/rho1", "vinet", seed, scr)
    # rho 0: no gain; a failed trial is not counted
    for seed in range(3):
        _add(study, "paper/rho0", "imu", seed, 0.55 + 0.01 * seed)
        _add(study, "paper/rho0", "image_pre", seed, 0.3)
        _add(study, "paper/rho0", "vinet_pre", seed, 0.55 + 0.01 * seed)
    _add(study, "paper/rho0", "vinet", 0, 0.0, state=TrialState.FAIL)
    bcg = _bench()
    out = tmp_path / "res" / "gain.json"
    assert bcg.main(["--storage", url, "--out", str(out)]) == 0
    body = json.loads(out.read_text())
    g1 = body["summary"]["paper"]["rho1"]["gains"]["vinet_pre"]
    assert g1["values"] == pytest.approx([0.10, 0.12, 0.08])
    assert g1["mean"] == pytest.approx(0.10)
    assert body["summary"]["paper"]["rho0"]["gains"]["vinet_pre"]["mean"] == pytest.approx(0.0)
    assert "vinet" not in body["summary"]["paper"]["rho0"]["gains"]  # its only trial failed
    assert body["provenance"]["args"]["storage"] == url and "commit" in body["provenance"]
    md = out.with_suffix(".md").read_text()
    assert "P1 (|G| < 0.05 under permuted and at rho 0): confirmed for rho 0" in md
    assert "P4 (IMU the same in every condition of a catalog): confirmed" in md
    assert "| paper | rho1 | +0.100 ± 0.050 |" in md
    assert (out.parent / "gain.png").stat().st_size > 1000


def test_a_missing_study_is_one_clear_error(tmp_path):
    bcg = _bench()
    url = f"sqlite:///{tmp_path / 'empty.db'}"
    optuna.create_study(study_name="other", storage=url)
    with pytest.raises(SystemExit, match="no study 'coupling'"):
        bcg.main(["--storage", url, "--out", str(tmp_path / "g.json")])
