"""The nested BorealTC protocol as sweep specs: the inner-fold split of the datamodule, the
specs' cells (folds × candidates × seeds), and the choice of a refit spec (``select:``) made on
the choosing spec's study: on hand-made trials of a real sqlite study, and end to end with tiny
real trainings (the synthetic datamodule) through ``sweep run``."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import optuna
import pytest
from optuna.trial import TrialState, create_trial
from sweep_helpers import write_spec

from vinet_lightning.data.splits import NONE, TEST, TRAIN, VAL, SplitSpec, assign_splits
from vinet_lightning.errors import ConfigError, UserError
from vinet_lightning.logs.importers.borealtc import import_borealtc
from vinet_lightning.sweep.__main__ import main
from vinet_lightning.sweep.analysis.borealtc import report
from vinet_lightning.sweep.analysis.borealtc_export import candidate_hparams, export_studies
from vinet_lightning.sweep.selection import choose
from vinet_lightning.sweep.spec import load_spec
from vinet_lightning.sweep.validate import validate_spec

INNER = "data.init_args.inner_fold"
CAT = "borealtc"  # conf/terrains/borealtc.yaml
TERRAINS = ["ASPHALT", "FLOORING", "ICE", "SANDY_LOAM", "SNOW"]


def _logs(n_per_terrain: int = 6, rng_seed: int = 3) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Samples of ``n_per_terrain`` logs per BorealTC terrain, of uneven lengths."""
    rng = np.random.default_rng(rng_seed)
    log_id, terrain = [], []
    for k in range(n_per_terrain * len(TERRAINS)):
        n = int(rng.integers(20, 60))
        log_id += [k] * n
        terrain += [TERRAINS[k % len(TERRAINS)]] * n
    log_id = np.array(log_id)
    return log_id, np.arange(len(log_id)) * 0.1, np.array(terrain)


def _logs_in(split: np.ndarray, log_id: np.ndarray, *codes: int) -> set[int]:
    return set(np.unique(log_id[np.isin(split, codes)]).tolist())


def test_inner_folds_split_only_the_outer_training_logs_as_a_split_of_those_logs_would():
    """Inner fold j of outer fold i: the outer test logs are in no split; the rest is split
    exactly as a by_log split over only the outer training logs (what the earlier bench script
    did by listing those logs as the sources); the inner test folds cover the training logs."""
    log_id, t, terrain = _logs()
    for fold in range(5):
        outer = assign_splits(log_id, t, terrain, SplitSpec("by_log", 0.1, folds=5, fold=fold), CAT)
        held = _logs_in(outer, log_id, TEST)
        train = _logs_in(outer, log_id, TRAIN, VAL)
        assert held and train and not held & train
        rows = np.isin(log_id, sorted(train))
        covered: set[int] = set()
        for j in range(2):
            spec = SplitSpec("by_log", 0.1, folds=5, fold=fold, inner_folds=2, inner_fold=j)
            inner = assign_splits(log_id, t, terrain, spec, CAT)
            assert (inner[np.isin(log_id, sorted(held))] == NONE).all()
            alone = assign_splits(
                log_id[rows], t[rows], terrain[rows], SplitSpec("by_log", 0.1, folds=2, fold=j), CAT
            )
            np.testing.assert_array_equal(inner[rows], alone)
            test = _logs_in(inner, log_id, TEST)
            assert test and test <= train and not test & covered
            covered |= test
        assert covered == train


def test_inner_folds_are_refused_without_outer_folds_or_out_of_range():
    with pytest.raises(ConfigError, match="inner_folds: 2 needs split by_log with folds > 1"):
        SplitSpec("by_log", inner_folds=2)
    with pytest.raises(ConfigError, match="inner_folds: 2 needs split by_log"):
        SplitSpec("all_known", folds=5, inner_folds=2)
    with pytest.raises(ConfigError, match=r"inner_fold: 2 not in \[0, 2\)"):
        SplitSpec("by_log", folds=5, inner_folds=2, inner_fold=2)


def test_the_nested_specs_cells_are_the_protocol():
    """Inner: 2 protocols × 5 outer folds × 2 candidates × 2 inner folds, seed 0, each on its
    inner fold of its outer fold; refit: 2 × 5 outer folds × 3 seeds, the candidate filled in
    from the inner study, the candidates (and protocols) being the inner spec's own."""
    inner = load_spec("borealtc_nested_inner")
    cells = inner.cells()
    assert len(cells) == 2 * 5 * 2 * 2 and {c.seed for c in cells} == {0}
    combos = {
        tuple(c.params[k] for k in ("protocol", "data.init_args.fold", "candidate", INNER))
        for c in cells
    }
    assert len(combos) == 40
    one = inner.settings_for(cells[0].params, 0)
    assert one["data.init_args.folds"] == 5 and one["data.init_args.inner_folds"] == 2
    assert one["data.init_args.seed"] == 0  # the split is the same for every training seed
    assert one["data.init_args.sources"] == "out/borealtc/partitions"
    hp = {o: candidate_hparams(c) for o, c in inner.choices["candidate"].items()}
    assert hp == {"f16e8": {"epochs": 8, "filters": 16}, "f32e12": {"epochs": 12, "filters": 32}}

    refit = load_spec("borealtc_nested")
    assert refit.select.spec == "borealtc_nested_inner" and refit.select.metric == "test/acc"
    assert refit.choices["candidate"] == inner.choices["candidate"]
    assert refit.choices["protocol"] == inner.choices["protocol"]
    assert len(refit.selection_combos()) == 10
    plan = refit.with_selection(None)  # what validation parses: every option it may choose
    assert len(plan.cells()) == 10 * 2 * 3
    chosen = {
        refit.selection_key(w): "f16e8" if w["data.init_args.fold"] == 1 else "f32e12"
        for w in refit.selection_combos()
    }
    cells = refit.with_selection(chosen).cells()
    assert len(cells) == 30 and {c.seed for c in cells} == {0, 1, 2}
    for c in cells:
        assert "inner_fold" not in json.dumps(c.params)
        expect = "f16e8" if c.params["data.init_args.fold"] == 1 else "f32e12"
        assert c.params["candidate"] == expect
    assert "data.init_args.inner_folds" not in refit.settings_for(cells[0].params, 0)
    # the select: is part of what the study refuses to change; other specs' hashes are not
    assert refit.fingerprint(None) != load_spec("borealtc_nested_check").fingerprint(None)
    assert load_spec("borealtc_svm").cells()[0].params["model"] == "svm"


@pytest.mark.parametrize(
    "name",
    ["borealtc_nested_inner", "borealtc_nested", "borealtc_nested_check_inner", "borealtc_svm"],
)
def test_the_nested_specs_parse_with_the_training_cli(name):
    spec = load_spec(name)
    assert validate_spec(spec.with_selection(None), None, check_data=False) >= 1


def _study(tmp_path: Path, name: str) -> optuna.Study:
    return optuna.create_study(study_name=name, storage=f"sqlite:///{tmp_path / 'o.db'}")


def _add(study: optuna.Study, params: dict, seed: int, acc: float | None) -> None:
    """A hand-made trial of the cell (``params``, ``seed``): COMPLETE with test/acc ``acc``,
    or FAIL for ``acc`` None."""
    key = json.dumps({"params": params, "seed": seed}, sort_keys=True)
    done = acc is not None
    study.add_trial(
        create_trial(
            state=TrialState.COMPLETE if done else TrialState.FAIL,
            value=0.5 if done else None,
            user_attrs={"cell": key, "metrics": {"test/acc": acc} if done else {}},
        )
    )


def _specs(tmp_path: Path, direction: str = "maximize"):
    """A choosing spec (cand × inner over fold) and a refit spec choosing cand per fold."""
    write_spec(
        tmp_path,
        "pick",
        choices={"cand": {"a": {"set": {"model.net.shared_dim": 16}}, "b": {}}},
        grid={"data.init_args.n_val": [16, 24], "cand": ["a", "b"], "model.net.dropout": [0.0]},
        table={"rows": ["cand"], "metrics": ["test/acc"]},
    )
    refit = write_spec(
        tmp_path,
        "refit",
        grid={"data.init_args.n_val": [16, 24]},
        seeds=[0, 1],
        select={
            "spec": str(tmp_path / "pick.yaml"),
            "choice": "cand",
            "by": ["data.init_args.n_val"],
            "metric": "test/acc",
            "direction": direction,
        },
        table={"rows": ["cand"], "metrics": ["test/acc"]},
    )
    return load_spec(refit), load_spec(tmp_path / "pick.yaml")


def _cell(n_val: int, cand: str) -> dict:
    return {"data.init_args.n_val": n_val, "cand": cand, "model.net.dropout": 0.0}


def test_choose_takes_the_best_mean_per_combination_ties_to_the_first(tmp_path):
    refit, pick = _specs(tmp_path)
    study = _study(tmp_path, "pick")
    _add(study, _cell(16, "a"), 0, 0.6)
    _add(study, _cell(16, "b"), 0, 0.7)
    _add(study, _cell(24, "a"), 0, 0.8)
    _add(study, _cell(24, "b"), 0, 0.8)  # a tie: the option listed first
    got = choose(refit, pick, study)
    by = {v["where"]["data.init_args.n_val"]: v for v in got.values()}
    assert by[16]["chosen"] == "b" and by[16]["mean"] == {"a": 0.6, "b": 0.7}
    assert by[24]["chosen"] == "a"
    resolved = refit.with_selection({k: v["chosen"] for k, v in got.items()})
    cells = resolved.cells()
    assert [(c.params["data.init_args.n_val"], c.params["cand"], c.seed) for c in cells] == [
        (16, "b", 0),
        (16, "b", 1),
        (24, "a", 0),
        (24, "a", 1),
    ]
    refit_min, _ = _specs(tmp_path, "minimize")
    by = {
        v["where"]["data.init_args.n_val"]: v["chosen"]
        for v in choose(refit_min, pick, study).values()
    }
    assert by == {16: "a", 24: "a"}


def test_choose_refuses_a_choice_on_part_of_the_inner_cells(tmp_path):
    refit, pick = _specs(tmp_path)
    study = _study(tmp_path, "pick")
    _add(study, _cell(16, "a"), 0, 0.6)
    _add(study, _cell(16, "b"), 0, None)  # failed: not a score
    _add(study, _cell(24, "a"), 0, 0.8)
    _add(study, _cell(24, "b"), 0, 0.8)
    with pytest.raises(UserError) as err:
        choose(refit, pick, study)
    msg = str(err.value)
    assert "missing: {'data.init_args.n_val': 16, 'cand': 'b'" in msg and "seed 0" in msg
    assert f"python -m vinet_lightning.sweep run {tmp_path / 'pick.yaml'}" in msg


def test_a_select_spec_is_refused_when_it_names_its_choice_or_lacks_its_by(tmp_path):
    _specs(tmp_path)
    bad = write_spec(
        tmp_path,
        "bad",
        grid={"data.init_args.n_val": [16], "cand": ["a"]},
        select={
            "spec": str(tmp_path / "pick.yaml"),
            "choice": "cand",
            "by": ["model.lr"],
            "metric": "val/acc",
        },
        table={"rows": ["cand"], "metrics": ["val/acc"]},
    )
    with pytest.raises(ConfigError, match="select: every grid block names the by parameters"):
        load_spec(bad)
    bad = write_spec(
        tmp_path,
        "bad2",
        grid={"data.init_args.n_val": [16]},
        select={
            "spec": str(tmp_path / "pick.yaml"),
            "choice": "nope",
            "by": ["model.lr"],
            "metric": "val/acc",
        },
    )
    with pytest.raises(ConfigError, match=r"select\.choice: 'nope' is not a choice of"):
        load_spec(bad)


def test_refit_through_sweep_run_trains_what_the_inner_trainings_chose(workdir, capsys):
    """Real tiny trainings: the choosing spec's 2 cells, then the refit spec's cell, which
    trains the option with the best val/acc there (recomputed here from the study); a rerun
    trains nothing more. Before the choosing study exists the refit is refused. (Several ``by``
    combinations: the hand-made studies above.)"""
    write_spec(
        workdir,
        "pick",
        choices={"cand": {"a": {"set": {"model.net.shared_dim": 16}}, "b": {}}},
        grid={"data.init_args.n_val": [16], "cand": ["a", "b"]},
        table={"rows": ["cand"], "metrics": ["val/acc"]},
    )
    refit = write_spec(
        workdir,
        "refit",
        grid={"data.init_args.n_val": [16]},
        select={
            "spec": str(workdir / "pick.yaml"),
            "choice": "cand",
            "by": ["data.init_args.n_val"],
            "metric": "val/acc",
        },
        table={"rows": ["data.init_args.n_val", "cand"], "metrics": ["val/acc"]},
    )
    with pytest.raises(SystemExit):
        main(["run", str(refit), "--no-progress"])
    err = capsys.readouterr().err
    assert "no study 'pick' to choose 'cand' from" in err and f"run {workdir / 'pick.yaml'}" in err
    assert main(["run", str(workdir / "pick.yaml"), "--no-progress"]) == 0
    storage = f"sqlite:///{workdir / 'registry/optuna.db'}"
    pick = optuna.load_study(study_name="pick", storage=storage)
    score: dict[int, dict[str, float]] = {}
    for t in pick.trials:
        assert t.state == TrialState.COMPLETE
        score.setdefault(t.params["data.init_args.n_val"], {})[t.params["cand"]] = t.user_attrs[
            "metrics"
        ]["val/acc"]
    expect = {n: max(["a", "b"], key=lambda o: s[o]) for n, s in score.items()}
    assert main(["run", str(refit), "--no-progress"]) == 0
    out = capsys.readouterr().out
    assert "select {'data.init_args.n_val': 16}" in out
    study = optuna.load_study(study_name="refit", storage=storage)
    ran = {t.params["data.init_args.n_val"]: t.params["cand"] for t in study.trials}
    assert ran == expect and all(t.state == TrialState.COMPLETE for t in study.trials)
    assert main(["run", str(refit), "--no-progress"]) == 0  # resumable: nothing left
    assert len(optuna.load_study(study_name="refit", storage=storage).trials) == 1
    assert f"| 16 | {expect[16]} |" in (workdir / "sweeps/results/refit/table.md").read_text()


ROOT = Path(__file__).resolve().parents[2]
FIXTURES = ROOT / "tests" / "logs" / "fixtures" / "borealtc"


@pytest.fixture
def partitions(tmp_path: Path) -> Path:
    """The BorealTC fixture CSVs (6 s of one run per terrain), each run four times, imported in
    2.9 s partitions: enough logs per terrain for a val log in every inner split."""
    src = tmp_path / "src"
    shutil.copytree(FIXTURES, src, ignore=shutil.ignore_patterns("*.md"))
    for t in TERRAINS:
        for copy in ("01", "02", "03"):
            for kind in ("imu", "pro"):
                shutil.copy(src / t / f"{kind}_00.csv", src / t / f"{kind}_{copy}.csv")
    import_borealtc(src, tmp_path / "parts", partition_s=2.9, progress=False)
    return tmp_path / "parts"


@pytest.mark.slow
def test_nested_protocol_on_the_fixture_partitions_through_sweeps_export_and_report(
    workdir, partitions
):
    """The whole path on the BorealTC fixture (outer fold 0 of 5, 2 inner folds, 2 tiny
    candidates, seeds 0 and 1): inner sweep, refit sweep, export, report; the report's own
    checks (the choice is the inner folds' best, the members ran the chosen candidate, on one
    data fingerprint) pass on the exported records, and the outer test logs were not read."""
    cands = {
        "small": {"set": {"model.net.spectral_filters": 4, "trainer.max_epochs": 1}},
        "big": {"set": {"model.net.spectral_filters": 8, "trainer.max_epochs": 2}},
    }
    fixed = {
        "data.init_args.seed": 0,
        "data.init_args.folds": 5,
        "data.init_args.batch_size": 16,
        "data.init_args.cache_dir": str(workdir / "cache"),
        "data.init_args.prep_config": str(ROOT / "conf/data/borealtc.yaml"),
        "trainer.enable_model_summary": False,
        "trainer.num_sanity_val_steps": 0,
        "trainer.logger.init_args.log_model": False,
    }
    base = [str(ROOT / "conf/experiment/borealtc.yaml")]
    sources = {"protocol": {"set": {"data.init_args.sources": str(partitions)}}}
    common = {"base": base, "objective": {"metric": "val/acc"}, "heartbeat": {"interval": 5}}
    inner = write_spec(
        workdir,
        "inner",
        **common,
        choices={"candidate": cands, "protocol": sources},
        fixed={**fixed, "data.init_args.inner_folds": 2},
        grid={
            "protocol": ["protocol"],
            "data.init_args.fold": [0],
            "candidate": ["small", "big"],
            "data.init_args.inner_fold": [0, 1],
        },
        table={"rows": ["candidate"], "metrics": ["test/acc"]},
    )
    refit = write_spec(
        workdir,
        "refit",
        **common,
        fixed=fixed,
        grid={"protocol": ["protocol"], "data.init_args.fold": [0]},
        seeds=[0, 1],
        select={
            "spec": str(inner),
            "choice": "candidate",
            "by": ["protocol", "data.init_args.fold"],
            "metric": "test/acc",
        },
        table={"rows": ["candidate"], "metrics": ["test/acc"]},
    )
    assert main(["run", str(inner), "--no-progress"]) == 0
    assert main(["run", str(refit), "--no-progress"]) == 0
    out = workdir / "report"
    n = export_studies(out, None, str(refit))
    assert n == 4 + 2
    recs = [json.loads(p.read_text()) for p in sorted((out / "runs").glob("*.json"))]
    outer = [r for r in recs if r["kind"] == "outer"]
    means = {}
    for c in cands:
        accs = [r["acc"] for r in recs if r["kind"] == "inner" and r["candidate"] == c]
        means[c] = sum(accs) / len(accs)
    best = max(cands, key=lambda c: means[c])
    assert {r["chosen"] for r in outer} == {best} and {r["seed"] for r in outer} == {0, 1}
    assert outer[0]["filters"] == {"small": 4, "big": 8}[best]
    assert outer[0]["epochs"] == {"small": 1, "big": 2}[best]
    # the inner datasets hold fewer windows than the outer training split they come from
    inner_rows = [r for r in recs if r["kind"] == "inner"]
    total = outer[0]["train_windows"] + outer[0]["val_windows"]
    assert all(
        r["train_windows"] + r["val_windows"] + r["test_windows"] == total for r in inner_rows
    )
    rows = report(out)
    (row,) = rows
    assert row["chosen"] == {0: best} and row["seeds"] == [0, 1]
    assert (
        "## Nested protocol: protocol / protocol / spectral / 10 channels"
        in (out / "results.md").read_text()
    )
    with pytest.raises(UserError, match="holds fold records that no export wrote"):
        (out / "runs" / "old.json").write_text(json.dumps(recs[0] | {"provenance": {}}))
        export_studies(out, None, str(refit))
