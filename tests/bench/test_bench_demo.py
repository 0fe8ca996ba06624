"""bench_demo: per-step seconds and the headline figures from a stamped `make demo` log."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from bench_helpers import load_bench

ROOT = Path(__file__).resolve().parents[2]


def _bench():
    return load_bench("bench_demo")


LOG = """\
10:00:00 == 1/10 simulate: a small dataset
10:01:30 .venv/bin/python -m vinet_lightning.sim dataset
10:02:00 == 2/10 prepare: logs -> samples
10:02:00 == 2/10 prepare: logs -> samples
10:02:10 │      test/majority_baseline      │        0.4850214123725891        │
10:02:10 │         test/acc_unknown         │        0.4022824466228485        │
10:02:10 │        test/balanced_acc         │       0.25423529744148254        │
10:02:10 │            test/regret            │        1.7244541645050049        │
10:02:10 │      test/regret/m_asphalt       │               0.0                │
10:03:00 == 3/10 controllers: a GP per terrain
10:04:00   [ ok ] val/acc >= 0.25: 0.9808
10:05:05 demo done
"""


def test_steps_total_and_figures_from_a_stamped_log(tmp_path):
    log = tmp_path / "demo.log"
    log.write_text(LOG)
    out = tmp_path / "demo_time.json"
    subprocess.run(
        [
            sys.executable,
            str(ROOT / "bench" / "bench_demo.py"),
            "--from-log",
            str(log),
            "--out",
            str(out),
        ],
        check=True,
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    res = json.loads(out.read_text())
    assert [(s["step"], s["seconds"]) for s in res["steps"]] == [(1, 120.0), (2, 60.0), (3, 125.0)]
    assert res["total_s"] == 305.0 and res["aim_met"] is True
    assert res["figures"] == {
        "val_acc": 0.9808,
        "test_acc_unknown": 0.4022824466228485,
        "test_majority_baseline": 0.4850214123725891,
        "test_balanced_acc": 0.25423529744148254,
        "test_regret": 1.7244541645050049,  # the whole set's, not a terrain's
    }
    assert res["provenance"]["args"]["from_log"] == str(log)


def test_a_run_over_the_aim_says_so():
    b = _bench()
    res = b.summarise([(0.0, "== 1/10 simulate: x"), (700.0, "done")], 0.0, 700.0)
    assert res["aim_met"] is False and res["steps"][0]["seconds"] == 700.0
