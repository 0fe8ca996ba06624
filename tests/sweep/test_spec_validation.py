"""Bad specs and storages are one clear error before any trial runs (the real CLI parser)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import optuna
import pytest
from sweep_helpers import env, write_spec

from vinet_lightning.errors import ConfigError, UserError
from vinet_lightning.sweep.spec import load_spec
from vinet_lightning.sweep.validate import validate_spec

REPO = Path(__file__).resolve().parents[2]


def test_every_shipped_spec_validates():
    """Each sweeps/*.yaml parses through the training CLI (data folders are not required)."""
    specs = sorted((REPO / "sweeps").glob("*.yaml"))
    names = {p.stem for p in specs}
    assert {"smoke", "cls5_comparison", "cls11_comparison", "ablation_cls5", "shared_dims",
            "sampling_rate", "tune"} <= names  # fmt: skip
    for path in specs:
        spec = load_spec(path)
        assert validate_spec(spec, spec.profile, check_data=False) >= 1, path
        if spec.is_grid:
            assert len(spec.cells()) == len({c.key for c in spec.cells()})


def test_unknown_cli_key_names_the_key(tmp_path):
    spec = load_spec(write_spec(tmp_path, "bad_key", grid={"model.net.shared_dimz": [16, 32]}))
    with pytest.raises(ConfigError, match=r"bad_key.yaml.*shared_dimz"):
        validate_spec(spec, None)


def test_wrong_value_type_is_refused(tmp_path):
    spec = load_spec(write_spec(tmp_path, "bad_type", grid={"model.net.shared_dim": ["wide"]}))
    with pytest.raises(ConfigError, match=r"model.net.shared_dim.*wide"):
        validate_spec(spec, None)


@pytest.mark.parametrize("grid", [{}, {"model.net.shared_dim": []}, []])
def test_empty_grid(tmp_path, grid):
    with pytest.raises(ConfigError, match=r"empty grid|exactly one of grid"):
        load_spec(write_spec(tmp_path, "empty", grid=grid))


def test_metric_training_never_logs(tmp_path):
    spec = load_spec(write_spec(tmp_path, "bad_metric", objective={"metric": "val/f1"}))
    with pytest.raises(ConfigError, match=r"objective.metric: 'val/f1' is not a metric"):
        validate_spec(spec, None)
    spec = load_spec(write_spec(tmp_path, "bad_inter", intermediate="test/acc"))
    with pytest.raises(ConfigError, match="not logged per epoch"):
        validate_spec(spec, None)


def test_missing_dataset_is_reported_with_the_command(tmp_path):
    spec = load_spec(
        write_spec(
            tmp_path,
            "no_data",
            base=[str(REPO / "conf/experiment/cls5.yaml")],
            fixed={"data.init_args.sources": str(tmp_path / "nowhere")},
        )
    )
    with pytest.raises(ConfigError, match=r"nowhere.*does not exist.*sim dataset"):
        validate_spec(spec, None)


def test_unreachable_storage_is_one_line_and_no_trial_runs(workdir):
    spec = write_spec(workdir, "tiny")
    res = subprocess.run(
        [
            sys.executable,
            "-m",
            "vinet_lightning.sweep",
            "run",
            str(spec),
            "--no-progress",
            "--storage",
            "postgresql://nobody@127.0.0.1:9/none",
        ],
        cwd=workdir,
        env=env(),
        capture_output=True,
        text=True,
        timeout=180,
    )
    assert res.returncode == 2, res.stderr
    err = [ln for ln in res.stderr.splitlines() if ln.startswith("error:")]
    assert len(err) == 1 and "cannot reach the Optuna storage" in err[0], res.stderr
    assert "Traceback" not in res.stderr
    assert not (workdir / "runs").exists()  # no trial started


def test_spec_errors_through_the_cli(workdir):
    spec = write_spec(workdir, "bad", grid={"model.net.nope": [1]})
    res = subprocess.run(
        [sys.executable, "-m", "vinet_lightning.sweep", "run", str(spec), "--no-progress"],
        cwd=workdir,
        env=env(),
        capture_output=True,
        text=True,
        timeout=180,
    )
    assert res.returncode == 2 and "model.net.nope" in res.stderr and "Traceback" not in res.stderr
    db = workdir / "registry/optuna.db"
    if db.exists():  # nothing was created for the bad spec
        assert not optuna.get_all_study_summaries(f"sqlite:///{db}")


def test_storage_error_in_process(tmp_path):
    from vinet_lightning.sweep.storage import open_storage

    with pytest.raises(UserError, match=r"nobody:\*\*\*@127.0.0.1:9"):
        open_storage("postgresql://nobody:secret@127.0.0.1:9/none")
