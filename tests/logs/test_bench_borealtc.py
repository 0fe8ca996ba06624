"""bench/bench_borealtc.py: the nested protocol on the fixture partitions (candidates chosen on
inner folds of the training logs only, several seeds, provenance in every file, resumable) and
the report's refusal of a row whose members disagree on a setting."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest
from test_borealtc import imported  # noqa: F401  (the fixture dataset, imported once)

ROOT = Path(__file__).resolve().parents[2]


def _bench():
    spec = importlib.util.spec_from_file_location(
        "bench_borealtc", ROOT / "bench" / "bench_borealtc.py"
    )
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _record(fold: int, seed: int, **changes) -> dict:
    r = {
        "protocol": "protocol",
        "setting": "protocol",
        "model": "spectral",
        "channels": 10,
        "fold": fold,
        "seed": seed,
        "tag": "nested",
        "class_names": ["A", "B"],
        "confusion": [[3, 1], [0, 4]],
        "acc": 0.875,
        "test_windows": 8,
        "train_windows": 20,
        "val_windows": 2,
        "best_epoch": 0,
        "val_acc": 0.5,
        "epochs": 8,
        "lr": 1e-3,
        "filters": 16,
        "wall_s": 1.0,
        "chosen": "f16e8",
        "inner_folds": 2,
        "candidates": {
            "f16e8": {"filters": 16, "epochs": 8},
            "f32e12": {"filters": 32, "epochs": 12},
        },
    }
    r.update(changes)
    return r


def test_report_refuses_a_row_whose_seeds_disagree(tmp_path, capsys):
    bench = _bench()
    runs = tmp_path / "runs"
    runs.mkdir()
    recs = [_record(0, 0), _record(0, 1), _record(1, 0, filters=32, epochs=12, chosen="f32e12")]
    for fold, best in ((0, "f16e8"), (1, "f32e12")):  # the inner folds that make those choices
        for j in range(2):
            for cand in ("f16e8", "f32e12"):
                recs.append(
                    {
                        "kind": "inner",
                        "protocol": "protocol",
                        "setting": "protocol",
                        "model": "spectral",
                        "channels": 10,
                        "outer_fold": fold,
                        "fold": j,
                        "candidate": cand,
                        "acc": 0.9 if cand == best else 0.8,
                    }
                )
    for i, r in enumerate(recs):
        (runs / f"r{i}.json").write_text(json.dumps(r))
    # folds may pick different candidates: the row is reported
    assert bench.main(["report", "--out", str(tmp_path)]) == 0
    row = json.loads((tmp_path / "results.json").read_text())["rows"][0]
    assert row["seeds"] == [0, 1] and row["chosen"] == {"0": "f16e8", "1": "f32e12"}
    md = (tmp_path / "results.md").read_text()
    assert "## Nested protocol" in md and "fold 0: `f16e8`, fold 1: `f32e12`" in md
    assert "partial: 2 of 5 outer folds done" in md  # no comparison with the 5-fold peer
    assert bench.versus_peer(95.0, 1.0).startswith("on par with the peer's 94.52 %")
    assert bench.versus_peer(96.0, 1.0).startswith("above")
    # a seed run with another learning rate: refused, naming the row, the setting and the member
    (runs / "r1.json").write_text(json.dumps(_record(0, 1, lr=3e-4)))
    assert bench.main(["report", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert (
        "protocol/protocol/spectral/10/nested" in err and "'lr'" in err and "seed 1: 0.0003" in err
    )


@pytest.mark.slow
def test_nested_protocol_on_fixture_partitions(imported, tmp_path, capsys):  # noqa: F811
    bench = _bench()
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
