"""sweep/analysis/fusion.py (coupling-fusion) on hand-made result files: F1-F3 judged on per-seed paired
intervals, reliance rows matched to their cell by sources, label and seed."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from analysis_helpers import analysis, refused

ROOT = Path(__file__).resolve().parents[3]


def _seeds(values):
    return {str(s): {"test/acc_unknown": v} for s, v in enumerate(values)}


def _row(cond, dropout, seed, both, imu_silenced):
    cat, _, c = cond.partition("/")
    cfg = "model/pretrained_lite0.yaml" + (" model/modality_dropout.yaml" if dropout else "")
    return {
        "label": f"experiment/cls5.yaml {cfg} seed_everything={seed} data.init_args.seed={seed}",
        "sources": f"out/coupling/{cat}_{c}",
        "both": both,
        "image_silenced": 0.3,
        "imu_silenced": imu_silenced,
    }


def test_predictions_are_judged_seed_by_seed(tmp_path):
    trials = {
        # paper: dropout +0.05 on every seed at rho 1 (whole interval above 0); rho 0 on par
        "paper": {
            "rho1": {
                "vinet_pre_spectral_mdrop": _seeds([0.55, 0.60, 0.65]),
                "vinet_pre_spectral": _seeds([0.50, 0.55, 0.60]),
            },
            "rho0": {
                "vinet_pre_spectral_mdrop": _seeds([0.50, 0.58, 0.52]),
                "vinet_pre_spectral": _seeds([0.52, 0.55, 0.53]),
            },
        },
        # s2: dropout is lower on every seed -> refuted
        "s2": {
            "rho1": {
                "vinet_pre_spectral_mdrop": _seeds([0.30, 0.31, 0.29]),
                "vinet_pre_spectral": _seeds([0.40, 0.42, 0.41]),
            },
        },
    }
    summary = {
        "paper": {"rho1": {"gains": {"vinet_pre_spectral_mdrop": {"mean": -0.02, "ci95": 0.05}}}},
        "s2": {"rho1": {"gains": {"vinet_pre_spectral_mdrop": {"mean": -0.20, "ci95": 0.05}}}},
    }
    gain = tmp_path / "gain.json"
    gain.write_text(json.dumps({"trials": trials, "summary": summary, "provenance": {}}))
    rows = [_row("paper/rho1", True, s, 0.6, 0.6 - c) for s, c in enumerate([0.20, 0.25, 0.30])] + [
        _row("paper/rho1", False, s, 0.55, 0.55 - c) for s, c in enumerate([0.0, 0.05, 0.02])
    ]
    rel = tmp_path / "rel.json"
    rel.write_text(json.dumps({"rows": rows, "provenance": {}}))
    out = tmp_path / "f" / "fusion.json"
    assert (
        analysis("coupling-fusion", "--gain", str(gain), "--reliance", str(rel), "--out", str(out))
        == 0
    )
    body = json.loads(out.read_text())
    assert body["F1"]["paper/rho1"]["values"] == pytest.approx([0.05, 0.05, 0.05])
    assert body["F1"]["s2/rho1"]["mean"] == pytest.approx(-0.11)
    assert "s2/rho0" not in body["F1"]  # not run
    assert body["F3"]["paper/rho1"]["difference"]["values"] == pytest.approx([0.2, 0.2, 0.28])
    md = out.with_suffix(".md").read_text().splitlines()
    f = {ln[2:4]: ln for ln in md if ln.startswith("- F")}
    assert ": refuted — paper/rho1 +0.050" in f["F1"]  # s2 below 0 on every seed
    assert f["F2"].startswith(
        "- F2 (with dropout, G at rho 1 reaches 0 or above on both catalogs): refuted"
    )
    assert "paper/rho1 G -0.020 ± 0.050 (reaches 0)" in f["F2"] and "(below 0)" in f["F2"]
    assert ": confirmed — paper/rho1: cost" in f["F3"]


def test_nothing_run_is_undecided_and_a_foreign_file_is_refused(tmp_path, capsys):
    gain = tmp_path / "gain.json"
    gain.write_text(json.dumps({"trials": {}, "summary": {}, "provenance": {}}))
    out = tmp_path / "fusion.json"
    assert analysis("coupling-fusion", "--gain", str(gain), "--out", str(out)) == 0
    md = out.with_suffix(".md").read_text()
    assert md.count("undecided (not run)") == 3
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"rows": []}))
    err = refused(capsys, "coupling-fusion", "--gain", str(bad), "--out", str(out))
    assert "not a bench result" in err
