"""bench/bench_borealtc.py: the nested protocol on the fixture partitions (candidates chosen on
inner folds of the training logs only, several seeds, provenance in every file, resumable); the
report's checks on fold records: tests/bench/test_borealtc_report.py."""

from __future__ import annotations

import json

import pytest
from test_borealtc import imported  # noqa: F401  (the fixture dataset, imported once)

from borealtc_records import load_bench


@pytest.mark.slow
def test_nested_protocol_on_fixture_partitions(imported, tmp_path, capsys):  # noqa: F811
    bench = load_bench()
    root, _, _ = imported
    out, cache = tmp_path / "out", tmp_path / "cache"
    argv = [
        "nested",
        "--parts",
        str(root / "parts"),
        "--cache",
        str(cache),
        "--out",
        str(out),
        "--folds",
        "0",
        "--inner-folds",
        "2",
        "--seeds",
        "0",
        "1",
        "--batch",
        "16",
        "--candidates",
        "small:filters=4,epochs=1",
        "big:filters=8,epochs=2",
    ]
    assert bench.main(argv) == 0
    runs = out / "runs"
    inner = sorted(runs.glob("*_inner*"))
    assert len(inner) == 4  # 2 candidates x 2 inner folds
    (choice,) = (out / "choices").glob("*.json")
    ch = json.loads(choice.read_text())
    assert ch["chosen"] in ("small", "big") and set(ch["inner_mean_acc"]) == {"small", "big"}
    # the candidate is chosen without the outer test logs
    assert ch["outer_test_logs"] and not set(ch["outer_test_logs"]) & set(ch["inner_logs"])
    seeds = sorted(runs.glob("*_nested_f0_s*.json"))
    assert [p.stem[-2:] for p in seeds] == ["s0", "s1"]
    for p in [*inner, *seeds, choice]:
        prov = json.loads(p.read_text())["provenance"]
        assert len(prov["commit"]) == 40 and prov["data"]["fingerprint"] and prov["args"]
    recs = [json.loads(p.read_text()) for p in seeds]
    assert {r["seed"] for r in recs} == {0, 1} and all(r["chosen"] == ch["chosen"] for r in recs)
    assert recs[0]["filters"] == {"small": 4, "big": 8}[ch["chosen"]]
    # resumable: a rerun trains nothing and rewrites nothing
    files = [*runs.glob("*.json"), choice]  # the choice record too: a resume keeps the first
    stamps = {p: p.stat().st_mtime_ns for p in files}
    capsys.readouterr()
    assert bench.main(argv) == 0
    assert "done already" in capsys.readouterr().out
    assert {p: p.stat().st_mtime_ns for p in files} == stamps
    assert bench.main(["report", "--out", str(out)]) == 0
    (row,) = json.loads((out / "results.json").read_text())["rows"]
    assert row["seeds"] == [0, 1] and row["folds"] == [0, 0]
    assert "1 × 2 seeds" in (out / "results.md").read_text()
