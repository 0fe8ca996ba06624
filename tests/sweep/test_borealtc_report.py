"""The BorealTC report (sweep/analysis/borealtc.py): a nested row is refused when its members disagree on anything
they must share: the data they ran on, the choice of the seeds of one fold, the hyper-parameters
of the chosen candidate, and the choice its inner folds make (real fold files written and read
back by the report)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import pytest

from borealtc_records import ROW, inner_choosing, outer, write_runs
from vinet_lightning.errors import UserError
from vinet_lightning.sweep.analysis import borealtc


def _report(tmp_path: Path, records: list[dict], capsys) -> tuple[int, str]:
    """The report through its CLI functions; (2, the error) for a refused row, as the CLI."""
    write_runs(tmp_path, records)
    capsys.readouterr()
    parser = argparse.ArgumentParser()
    borealtc.add_arguments(parser)
    try:
        return borealtc.run(parser.parse_args(["--out", str(tmp_path)])), ""
    except UserError as exc:
        return 2, str(exc)


@pytest.fixture
def good() -> list[dict]:
    return [
        outer(0, 0),
        outer(0, 1),
        outer(1, 0, "f32e12"),
        outer(1, 1, "f32e12"),
        *inner_choosing(0, "f16e8"),
        *inner_choosing(1, "f32e12"),
    ]


def test_a_consistent_nested_row_is_reported(tmp_path, capsys, good):
    rc, err = _report(tmp_path, good, capsys)
    assert rc == 0, err
    row = json.loads((tmp_path / "results.json").read_text())["rows"][0]
    assert row["chosen"] == {"0": "f16e8", "1": "f32e12"} and row["seeds"] == [0, 1]


def test_members_on_other_data_are_refused(tmp_path, capsys, good):
    good[1] = outer(0, 1, data="other")
    rc, err = _report(tmp_path, good, capsys)
    assert rc == 2
    assert ROW in err and "data fingerprint" in err and "fold 0 seed 1: 'other'" in err
    # a member without provenance (a fold file from before provenance) among recorded ones
    good[1] = {k: v for k, v in outer(0, 1).items() if k != "provenance"}
    rc, err = _report(tmp_path, good, capsys)
    assert rc == 2 and "fold 0 seed 1: 'none recorded'" in err
    assert not (tmp_path / "results.md").exists()  # nothing written


def test_seeds_of_one_fold_with_another_choice_are_refused(tmp_path, capsys, good):
    good[1] = outer(0, 1, "f32e12")  # folds may choose differently, the seeds of one may not
    rc, err = _report(tmp_path, good, capsys)
    assert rc == 2
    assert f"{ROW} fold 0" in err and "'chosen'" in err and "fold 0 seed 1: 'f32e12'" in err


def test_seeds_of_one_fold_on_another_split_are_refused(tmp_path, capsys, good):
    good[1] = outer(0, 1, test_windows=9)
    rc, err = _report(tmp_path, good, capsys)
    assert rc == 2 and f"{ROW} fold 0" in err and "'test_windows'" in err


def test_a_member_not_run_with_its_candidate_is_refused(tmp_path, capsys, good):
    good[2] = outer(1, 0, "f32e12", filters=16)
    good[3] = outer(1, 1, "f32e12", filters=16)
    rc, err = _report(tmp_path, good, capsys)
    assert rc == 2
    assert "fold 1 seed 0 ran with filters 16 (candidate: 32)" in err and "'f32e12'" in err


def test_a_choice_its_inner_folds_do_not_make_is_refused(tmp_path, capsys, good):
    records = [r for r in good if not (r.get("kind") == "inner" and r["outer_fold"] == 1)]
    rc, err = _report(tmp_path, records + inner_choosing(1, "f16e8"), capsys)
    assert rc == 2
    assert "fold 1 ran 'f32e12', but its inner folds choose 'f16e8'" in err
    # an inner result missing: the choice cannot be checked
    rc, err = _report(tmp_path, records + inner_choosing(1, "f32e12")[:-1], capsys)
    assert rc == 2 and "inner-fold results are incomplete (missing: f32e12 inner 1)" in err


def test_folds_with_fewer_seeds_are_said_and_the_aim_waits_for_all_folds(tmp_path, capsys, good):
    rc, err = _report(tmp_path, [r for r in good if r.get("seed") != 1 or r["fold"] != 1], capsys)
    assert rc == 0, err
    md = (tmp_path / "results.md").read_text()
    assert "| 2 (3 runs; seeds per fold 2/1) |" in md
    assert "seeds done per fold [2, 1]" in md
    assert "aim ≥ 95.5 %: not decided (2 of 5 outer folds done)" in md
    bench = borealtc
    assert bench.aim_status("protocol", 95.6, 0.7, 5).startswith("aim ≥ 95.5 %: met (mean 95.60")
    assert bench.aim_status("by_log", 89.0, 2.0, 5).startswith("aim ≥ 90.0 %: not met")


def test_folds_choosing_differently_are_reported_and_another_lr_is_refused(tmp_path, capsys, good):
    """Folds may pick different candidates (the row is reported, partial: no comparison with the
    5-fold peer); a seed run with another learning rate is refused, naming the row, the setting
    and the member."""
    records = [r for r in good if r.get("seed") != 1 or r["fold"] != 1]
    rc, err = _report(tmp_path, records, capsys)
    assert rc == 0, err
    row = json.loads((tmp_path / "results.json").read_text())["rows"][0]
    assert row["seeds"] == [0, 1] and row["chosen"] == {"0": "f16e8", "1": "f32e12"}
    md = (tmp_path / "results.md").read_text()
    assert "## Nested protocol" in md and "fold 0: `f16e8`, fold 1: `f32e12`" in md
    assert "partial: 2 of 5 outer folds done" in md
    bench = borealtc
    assert bench.versus_peer(95.0, 1.0).startswith("on par with the peer's 94.52 %")
    assert bench.versus_peer(96.0, 1.0).startswith("above")
    records[1] = outer(0, 1, lr=3e-4)
    rc, err = _report(tmp_path, records, capsys)
    assert rc == 2 and ROW in err and "'lr'" in err and "seed 1: 0.0003" in err
