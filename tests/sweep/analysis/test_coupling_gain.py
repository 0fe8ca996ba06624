"""sweep/analysis/coupling_gain.py (coupling-gain) on a real Optuna sqlite study with hand-made trials: the gain is
paired by seed, the predictions are judged, and the files are written with provenance."""

from __future__ import annotations

import json
from pathlib import Path

import optuna
import pytest
from analysis_helpers import analysis, refused
from optuna.distributions import CategoricalDistribution
from optuna.trial import TrialState, create_trial

ROOT = Path(__file__).resolve().parents[3]
CONDITIONS = [f"paper/{c}" for c in ("rho0", "rho0.5", "rho1", "permuted", "authored")] + [
    "s2/rho1",
    "s2/rho0",
]


def _add(study, condition, model, seed, acc, state=TrialState.COMPLETE):
    cell = {"params": {"condition": condition, "model": model}, "seed": seed}
    study.add_trial(
        create_trial(
            state=state,
            value=0.9 if state == TrialState.COMPLETE else None,
            params={"condition": condition, "model": model, "seed": seed},
            distributions={
                "condition": CategoricalDistribution(CONDITIONS),
                "model": CategoricalDistribution(
                    [
                        "imu",
                        "image_pre",
                        "vinet_pre",
                        "vinet",
                        "imu_spectral",
                        "vinet_pre_spectral_mdrop",
                    ]
                ),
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
    out = tmp_path / "res" / "gain.json"
    assert analysis("coupling-gain", "--storage", url, "--out", str(out)) == 0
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
    # P3 at rho 1: vinet_pre - vinet per seed +0.15, +0.14, +0.16, above 0; rho 0 has no scratch
    assert (
        "P3 (pre-training helps only where rho > 0; vinet_pre - vinet per seed): confirmed — "
        "rho1 +0.150 ± 0.025 (above 0)" in md
    )
    assert (out.parent / "gain.png").stat().st_size > 1000


def _condition(study, condition, gains, seeds=(0, 1, 2)):
    """IMU 0.5, image 0.4 and VINet pre-trained 0.5 + ``gains`` seed by seed."""
    for seed, g in zip(seeds, gains):
        _add(study, condition, "imu", seed, 0.5)
        _add(study, condition, "image_pre", seed, 0.4)
        _add(study, condition, "vinet_pre", seed, 0.5 + g)


def test_verdicts_judge_intervals_of_per_seed_differences(tmp_path):
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    url = f"sqlite:///{tmp_path / 'optuna.db'}"
    study = optuna.create_study(study_name="coupling", storage=url, direction="maximize")
    _condition(study, "paper/rho0", [0.04, -0.03, 0.05])  # mean inside the band, interval not
    _condition(study, "paper/permuted", [0.01, -0.01, 0.0])  # wholly inside the band
    _condition(study, "paper/rho0.5", [0.05, 0.06, 0.07])
    _condition(study, "paper/rho1", [0.12, 0.04, 0.10])  # above rho 0.5 on average, not per seed
    _condition(study, "paper/authored", [0.03, 0.0, 0.06])  # on par with rho 0 (and rho 1)
    # VINet scratch: at rho 1 seed 0 failed, so the pairs are seeds 1 and 2 (not positions 0, 1)
    _add(study, "paper/rho1", "vinet", 0, 0.0, state=TrialState.FAIL)
    _add(study, "paper/rho1", "vinet", 1, 0.44)  # vinet_pre 0.54 -> +0.10
    _add(study, "paper/rho1", "vinet", 2, 0.50)  # vinet_pre 0.60 -> +0.10
    for seed in range(3):  # at rho 0 pre-training changes nothing
        _add(study, "paper/rho0", "vinet", seed, [0.54, 0.47, 0.55][seed])
    out = tmp_path / "gain.json"
    assert analysis("coupling-gain", "--storage", url, "--out", str(out)) == 0
    lines = {
        ln[2:4]: ln for ln in out.with_suffix(".md").read_text().splitlines() if ln[:3] == "- P"
    }
    assert lines["P1"].startswith(
        "- P1 (|G| < 0.05 under permuted and at rho 0): undecided (the interval straddles the "
        "band) — G(rho 0) +0.020 ± 0.108 (straddles ±0.05), G(permuted) +0.000 ± 0.025 "
        "(inside ±0.05)."
    )
    # the means rise (0.087 > 0.060 > 0.020); per seed both steps hold 0
    assert lines["P2"].startswith(
        "- P2 (G(1) > G(0.5) > G(0)): undecided (G(1) - G(0.5) on par, G(0.5) - G(0) on par)"
    )
    assert (
        "G(1) - G(0.5) +0.027 ± 0.112 (on par), G(0.5) - G(0) +0.040 ± 0.108 (on par)"
        in lines["P2"]
    )
    assert "rho1 +0.100 ± 0.000 (above 0)" in lines["P3"]  # by position: +0.18, +0.04
    assert "rho0 +0.000 ± 0.000 (on par)" in lines["P3"]
    assert lines["P3"].startswith(
        "- P3 (pre-training helps only where rho > 0; vinet_pre - vinet per seed): confirmed"
    )
    # its mean 0.030 lies between 0.020 and 0.087; per seed it is on par with both ends
    assert lines["P5"].startswith(
        "- P5 (authored between rho 0 and rho 1): undecided (on par with G(0) and G(1))"
    )
    assert "G(authored) - G(1) -0.057 ± 0.072 (on par)" in lines["P5"]


def test_a_missing_study_is_one_clear_error(tmp_path, capsys):
    url = f"sqlite:///{tmp_path / 'empty.db'}"
    optuna.create_study(study_name="other", storage=url)
    err = refused(capsys, "coupling-gain", "--storage", url, "--out", str(tmp_path / "g.json"))
    assert "no study 'coupling'" in err


def _spec(tmp_path, name, conditions):
    """A sweep spec file whose conditions are ``conditions`` (the bench reads its name, seeds
    and each condition's sources)."""
    cond = "\n".join(
        f"    {c}: {{set: {{data.init_args.sources: out/{c.replace('/', '_')}}}}}"
        for c in conditions
    )
    path = tmp_path / f"{name}.yaml"
    path.write_text(
        f"description: {name}\nbase: [conf/experiment/synthetic.yaml]\n"
        f"choices:\n  condition:\n{cond}\n  model:\n    imu: {{}}\n    image_pre: {{}}\n"
        "    vinet_pre: {}\n"
        f"grid:\n  - {{condition: [{', '.join(conditions)}], model: [imu, image_pre, vinet_pre]}}\n"
        "seeds: [0, 1, 2]\nobjective: {metric: val/acc, direction: maximize}\n",
        encoding="utf-8",
    )
    return str(path)


def test_several_specs_pool_their_catalogs_and_refuse_a_cell_in_two(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(ROOT)  # the specs' base config is the repository's
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    url = f"sqlite:///{tmp_path / 'optuna.db'}"
    a = optuna.create_study(study_name="cpa", storage=url, direction="maximize")
    b = optuna.create_study(study_name="cpb", storage=url, direction="maximize")
    _condition(a, "paper/rho1", [0.1, 0.2, 0.3])
    _condition(b, "s2/rho1", [0.0, 0.05, 0.1])
    _condition(b, "s2/rho0", [0.0, 0.0, 0.0])
    for seed in range(3):  # a spectral-IMU fusion: measured against the spectral IMU branch
        _add(b, "s2/rho1", "imu_spectral", seed, 0.6)
        _add(b, "s2/rho1", "vinet_pre_spectral_mdrop", seed, 0.65)
    specs = [_spec(tmp_path, "cpa", ["paper/rho1"]), _spec(tmp_path, "cpb", ["s2/rho1", "s2/rho0"])]
    out = tmp_path / "all" / "gain.json"
    assert analysis("coupling-gain", "--spec", *specs, "--storage", url, "--out", str(out)) == 0
    body = json.loads(out.read_text())
    assert body["study"] == ["cpa", "cpb"]
    assert sorted(body["provenance"]["spec_fingerprint"]) == ["cpa", "cpb"]
    summary = body["summary"]
    assert summary["paper"]["rho1"]["gains"]["vinet_pre"]["mean"] == pytest.approx(0.2)
    assert summary["s2"]["rho1"]["gains"]["vinet_pre"]["values"] == pytest.approx([0, 0.05, 0.1])
    md = out.with_suffix(".md").read_text()
    assert "| s2 | rho0 | +0.000 ± 0.000 |" in md and "| paper | rho1 |" in md
    gs = summary["s2"]["rho1"]["gains"]["vinet_pre_spectral_mdrop"]
    assert gs["values"] == pytest.approx([0.05, 0.05, 0.05])  # 0.65 - max(0.6, 0.4)
    assert "G(VINet pre-trained, spectral IMU, modality dropout)" in md
    assert "G(VINet pre-trained, spectral IMU) |" not in md  # not run in these studies
    # the same cell completed in both studies: refused, naming both
    _add(b, "paper/rho1", "imu", 1, 0.5)
    specs[1] = _spec(tmp_path, "cpb", ["s2/rho1", "s2/rho0", "paper/rho1"])
    err = refused(capsys, "coupling-gain", "--spec", *specs, "--storage", url, "--out", str(out))
    assert "paper/rho1 imu seed 1 is in both studies 'cpa' and 'cpb'" in err
    # --study names one study only
    err = refused(
        capsys,
        "coupling-gain",
        "--spec",
        *specs,
        "--study",
        "cpa",
        "--storage",
        url,
        "--out",
        str(out),
    )
    assert "--study names the study of one spec" in err
