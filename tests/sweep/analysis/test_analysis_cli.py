"""``python -m vinet_lightning.sweep.analysis NAME``: one sub-command per analysis with the old
scripts' flags, unknown arguments refused except where they go on to the training CLI, and the
s1 diagnosis's simulator part read from a file (nav.label_spread writes it)."""

from __future__ import annotations

import json
import sqlite3
import subprocess
import sys

import pytest
from analysis_helpers import refused

from vinet_lightning.nav import label_spread
from vinet_lightning.sweep.analysis.__main__ import ANALYSES, build_parser, main

#: the flags each old bench script took (bench/<script>.py before issue 29)
FLAGS = {
    "coupling-gain": {"--spec", "--study", "--storage", "--out"},
    "coupling-fusion": {"--gain", "--reliance", "--out"},
    "coupling-frozen": {"--datasets", "--root", "--seeds", "--out", "--merge", "--rejudge"},
    "coupling-diagnosis": {
        "--logs", "--duration", "--frames", "--rho", "--seed", "--no-lite0", "--appearances",
        "--out",
    },
    "coupling-probe": {
        "--conditions", "--logs", "--duration", "--frames", "--window", "--seed", "--metric",
        "--labels-material", "--out",
    },
    "modality-reliance": {"--sources", "--metric", "--out"},
    "s1-diagnosis": {
        "--out", "--mlflow-db", "--controllers", "--fit-seeds", "--fit-duration", "--no-sim",
        "--reuse-sim",
    },
    "pairing-skew": {"--ckpt", "--config", "--out", "--stages"},
    "imu-bands": {"--seconds", "--out"},
    "baselines": {"--data", "--profile", "--models", "--root", "--out"},
}  # fmt: skip


def _subparsers():
    ap = build_parser()
    (action,) = [a for a in ap._actions if a.dest == "name"]
    return ap, action.choices


def test_every_analysis_keeps_its_script_flags():
    _, subs = _subparsers()
    # borealtc (sweep/analysis/borealtc.py) is tested by tests/sweep/test_borealtc_*.py
    assert set(subs) == set(ANALYSES) == {*FLAGS, "borealtc"}
    for name, flags in FLAGS.items():
        have = {o for a in subs[name]._actions for o in a.option_strings} - {"-h", "--help"}
        assert have == flags, name


def test_help_imports_no_training_stack():
    code = (
        "import sys; from vinet_lightning.sweep.analysis.__main__ import main\n"
        "try:\n    main(['--help'])\nexcept SystemExit:\n    pass\n"
        "print(sorted(m for m in ('lightning', 'sklearn', 'timm', 'scipy.signal') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip().splitlines()[-1] == "[]"


def test_unknown_arguments_are_refused_but_baselines_pass_them_on(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["coupling-fusion", "--bogus"])
    assert exc.value.code == 2 and "unrecognized arguments: --bogus" in capsys.readouterr().err
    ap, _ = _subparsers()
    args, extra = ap.parse_known_args(
        ["baselines", "--models", "svm_pca", "--trainer.max_epochs=8"]
    )
    assert args.models == "svm_pca" and extra == ["--trainer.max_epochs=8"]
    args = ap.parse_args(
        ["pairing-skew", "--ckpt", "b.ckpt", "--config", "c.yaml", "--", "--x", "1"]
    )
    assert args.extra == ["--x", "1"] and args.config == ["c.yaml"]


def test_s1_diagnosis_takes_its_simulator_part_from_a_file(tmp_path, capsys):
    err = refused(capsys, "s1-diagnosis", "--out", str(tmp_path / "s1.json"))
    assert (
        "python -m vinet_lightning.nav.label_spread --controllers out/sampled_s1/controllers" in err
    )
    assert "--fit-seeds 1 2 --fit-duration 80" in err and "--reuse-sim" in err
    bad = tmp_path / "other.json"
    bad.write_text(json.dumps({"rows": []}))
    err = refused(capsys, "s1-diagnosis", "--reuse-sim", str(bad), "--out", str(tmp_path / "o"))
    assert f"--reuse-sim {bad}: not a result file with a 'simulator' part" in err
    # with no MLflow store: one clear error naming it, nothing written
    empty = tmp_path / "mlflow.db"
    sqlite3.connect(empty).executescript("create table experiments (name text, experiment_id int);")
    err = refused(
        capsys, "s1-diagnosis", "--no-sim", "--mlflow-db", str(empty), "--out", str(tmp_path / "o")
    )
    assert f"{empty}: no finished coupling_ext runs of catalog s1" in err
    assert not (tmp_path / "o").exists()


def test_label_spread_refuses_a_missing_controllers_folder(tmp_path, capsys):
    missing = tmp_path / "none"
    with pytest.raises(SystemExit) as exc:
        label_spread.main(["--controllers", str(missing), "--out", str(tmp_path / "sim.json")])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and str(missing) in err
    assert not (tmp_path / "sim.json").exists()
