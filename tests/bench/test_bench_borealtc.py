"""bench/bench_borealtc.py times the import and the cache build only: on the fixture CSVs it
writes the figures with their provenance; the former training subcommands say where they went."""

from __future__ import annotations

import json
from pathlib import Path

from bench_helpers import load_bench

FIXTURES = Path(__file__).resolve().parents[1] / "logs" / "fixtures" / "borealtc"


def test_the_import_is_timed_and_written(tmp_path, capsys):
    bench = load_bench("bench_borealtc")
    out = tmp_path / "borealtc_import.json"
    assert bench.main(["--src", str(FIXTURES), "--workers", "1", "--out", str(out)]) == 0
    res = json.loads(out.read_text())
    assert res["runs"] == 5 and res["partitions"] >= 5 and res["windows"] > 0
    assert res["import_runs_s"] >= 0 and res["cache_partitions_s"] >= 0
    assert len(res["provenance"]["commit"]) == 40 and res["provenance"]["data"]
    assert bench.main(["import", "--src", str(tmp_path / "none")]) == 0  # no dataset: no figure
    assert "nothing to time" in capsys.readouterr().out


def test_the_training_subcommands_point_to_the_sweeps(capsys):
    bench = load_bench("bench_borealtc")
    for cmd, where in (("nested", "borealtc_nested_inner"), ("report", "sweep.analysis borealtc")):
        assert bench.main([cmd, "--folds", "0"]) == 2
        assert where in capsys.readouterr().err
