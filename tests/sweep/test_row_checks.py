"""The settings each trial records, the table's refusal of a row whose seeds disagree on them,
and provenance.json beside the tables (real Optuna storages, real config files)."""

from __future__ import annotations

import json
import shutil

import optuna
import pytest
from sweep_helpers import write_spec

from vinet_lightning.config import conf_path
from vinet_lightning.errors import UserError
from vinet_lightning.sweep.results import write_tables
from vinet_lightning.sweep.row_checks import SETTINGS_ATTR, check_rows, trial_settings
from vinet_lightning.sweep.spec import load_spec
from vinet_lightning.sweep.worker import trial_args


def _study(workdir, spec, settings: list[dict]) -> optuna.Study:
    study = optuna.create_study(
        study_name=spec.name, direction="maximize", storage=f"sqlite:///{workdir / 'optuna.db'}"
    )
    cell = next(iter(spec.cells()))
    for s in settings:
        study.add_trial(
            optuna.trial.create_trial(
                state=optuna.trial.TrialState.COMPLETE,
                value=0.5,
                user_attrs={"group": cell.group, "metrics": {"val/acc": 0.5}, SETTINGS_ATTR: s},
            )
        )
    return study


def test_a_row_whose_seeds_ran_other_settings_is_refused(workdir):
    base = workdir / "base.yaml"
    shutil.copy(conf_path("experiment", "synthetic.yaml"), base)
    spec = load_spec(
        write_spec(
            workdir, "rows", base=[str(base)], seeds=[0, 1], grid={"model.net.shared_dim": [16]}
        )
    )
    managed = {"trainer.default_root_dir": "runs/t0"}
    params = {"model.net.shared_dim": 16}

    def settings(seed):
        return trial_settings("fit", trial_args(spec, None, params, seed, managed), seed, managed)

    s0, s1 = settings(0), settings(1)
    assert s0["configs"][str(base)] != "missing" and "seed_everything" not in s0["cli"]
    assert "trainer.default_root_dir" not in s0["cli"] and s0["cli"]["model.net.shared_dim"] == "16"
    assert len(s0["commit"]) == 40
    ok = _study(workdir, spec, [s0, s1])
    check_rows(ok, spec)  # seeds may differ in the seed (and the commit) only
    out = workdir / "tables"
    files = write_tables(ok, spec, out)
    prov = json.loads((out / "provenance.json").read_text())
    assert out / "provenance.json" in files and len(prov["trials"]) == 2
    assert prov["provenance"]["commit"] == s0["commit"]
    assert {t["seed"] for t in prov["trials"].values()} == {0, 1}

    # the base config edited between the two seeds: refused, naming the row and the file
    base.write_text(base.read_text() + "\n# edited\n")
    bad = _study(
        workdir,
        load_spec(
            write_spec(
                workdir,
                "rows2",
                base=[str(base)],
                seeds=[0, 1],
                grid={"model.net.shared_dim": [16]},
            )
        ),
        [s0, settings(1)],
    )
    with pytest.raises(UserError, match=rf"row 'rows2: .*configs\.{base}"):
        check_rows(bad, load_spec(workdir / "rows2.yaml"))
    with pytest.raises(UserError, match="disagree on setting"):
        write_tables(bad, load_spec(workdir / "rows2.yaml"), workdir / "t2")
    assert not (workdir / "t2" / "table.md").exists()  # nothing written


def _settings(seed: int, cli: dict, commit: str = "a" * 40) -> dict:
    return {
        "command": "fit",
        "configs": {"base.yaml": "f" * 64},
        "cli": cli,
        "seed": seed,
        "commit": commit,
        "dirty": seed == 1,
    }


def test_seeds_may_differ_in_seed_commit_and_dirty_only(workdir):
    base = [str(conf_path("experiment", "synthetic.yaml"))]

    def check(name: str, settings: list[dict]) -> None:
        spec = load_spec(
            write_spec(workdir, name, base=base, seeds=[0, 1], grid={"model.net.shared_dim": [16]})
        )
        check_rows(_study(workdir, spec, settings), spec)

    cli = {"model.net.shared_dim": "16"}
    check("rows3", [_settings(0, cli), _settings(1, cli, "b" * 40)])
    # a CLI setting differing between the seeds: refused, naming the row and the setting
    with pytest.raises(UserError, match=r"row 'rows4: .*'cli\.model\.lr'.*trial 1: '0.1'"):
        check(
            "rows4",
            [_settings(0, {**cli, "model.lr": "0.001"}), _settings(1, {**cli, "model.lr": "0.1"})],
        )
    # a CLI setting whose name ends in `.seed` is a setting, not the trial's seed
    with pytest.raises(UserError, match=r"'cli\.data\.init_args\.augment\.seed'"):
        check(
            "rows5",
            [
                _settings(0, {"data.init_args.augment.seed": "1"}),
                _settings(1, {"data.init_args.augment.seed": "2"}),
            ],
        )
    # a trial from before settings were recorded, beside a recorded one: refused
    with pytest.raises(UserError, match=r"\(absent\)"):
        check("rows6", [_settings(0, cli), {}])


def test_provenance_records_each_trials_dataset_fingerprint(workdir, monkeypatch):
    import mlflow

    uri = f"sqlite:///{workdir / 'mlflow.db'}"
    monkeypatch.setenv("MLFLOW_TRACKING_URI", uri)
    # the URI named: an earlier test's mlflow.set_tracking_uri outranks the environment
    c = mlflow.MlflowClient(tracking_uri=uri)
    exp = c.create_experiment("fp")
    runs = []
    for fp in ("d0d0d0d0", "d1d1d1d1", None):
        run = c.create_run(exp)
        if fp:
            c.set_tag(run.info.run_id, "data_fingerprint", fp)
        runs.append(run.info.run_id)
    spec = load_spec(
        write_spec(
            workdir,
            "fp",
            base=[str(conf_path("experiment", "synthetic.yaml"))],
            seeds=[0, 1, 2, 3],
            grid={"model.net.shared_dim": [16]},
        )
    )
    study = optuna.create_study(
        study_name=spec.name, direction="maximize", storage=f"sqlite:///{workdir / 'optuna.db'}"
    )
    group = next(iter(spec.cells())).group
    for i, run_id in enumerate([*runs, "0" * 32]):  # the last run is not in the store
        study.add_trial(
            optuna.trial.create_trial(
                state=optuna.trial.TrialState.COMPLETE,
                value=0.5,
                user_attrs={
                    "group": group,
                    "metrics": {"val/acc": 0.5},
                    SETTINGS_ATTR: _settings(i, {"model.net.shared_dim": "16"}),
                    "mlflow_run_id": run_id,
                },
            )
        )
    write_tables(study, spec, workdir / "tables")
    prov = json.loads((workdir / "tables" / "provenance.json").read_text())
    got = [prov["trials"][str(n)]["data_fingerprint"] for n in range(4)]
    assert got[:3] == ["d0d0d0d0", "d1d1d1d1", "not recorded"]
    assert got[3].startswith("not recorded (run not in the tracking store")
    datasets = prov["provenance"]["data"]["datasets"]["fingerprint"]
    assert "d0d0d0d0" in datasets and "d1d1d1d1" in datasets
