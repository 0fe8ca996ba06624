"""bench/_common.py: the summaries, CPU seconds and result writing every bench script uses."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
from bench_helpers import load_bench


def test_ms_matches_numpy_and_keeps_the_keys_asked_for():
    bc = load_bench("_common")
    s = list(np.random.default_rng(0).exponential(0.01, 101))
    got = bc.ms(s, ("steps", "median", "p90", "p99", "max", "mean"), digits=9)
    a = 1e3 * np.asarray(s)
    assert got["steps"] == 101
    for key, want in (
        ("median_ms", np.median(a)),
        ("p90_ms", np.percentile(a, 90)),
        ("p99_ms", np.percentile(a, 99)),
        ("max_ms", a.max()),
        ("mean_ms", a.mean()),
    ):
        assert abs(got[key] - want) < 1e-6, key
    assert list(bc.ms([0.002], ("median", "p99"))) == ["median_ms", "p99_ms"]


def test_cpu_seconds_count_a_waited_for_child(tmp_path):
    bc = load_bench("_common")
    spin = "import time\nt = time.process_time()\nwhile time.process_time() - t < 0.3: pass\n"
    _, wall, cpu = bc.timed_cpu(subprocess.run, [sys.executable, "-c", spin], check=True)
    assert cpu >= 0.3 and wall >= 0.3
    before = bc.cpu_s(own=False)
    subprocess.run([sys.executable, "-c", spin], check=True)
    assert bc.cpu_s(own=False) - before >= 0.3


def test_write_adds_the_provenance_and_error_says_what(tmp_path, capsys):
    bc = load_bench("_common")
    out = tmp_path / "r.json"
    assert bc.write(out, {"median_ms": 1.5}, args={"n": 3}, seed=0) == out
    res = json.loads(out.read_text())
    assert res["median_ms"] == 1.5 and res["provenance"]["args"] == {"n": 3}
    assert len(res["provenance"]["commit"]) == 40 and f"wrote {out}" in capsys.readouterr().out
    assert bc.error("x.json: missing") == 2
    assert capsys.readouterr().err == "error: x.json: missing\n"
    assert bc.best_of(lambda: None, 3, 10) >= 0
