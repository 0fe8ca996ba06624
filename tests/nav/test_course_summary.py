"""What `nav navigate` prints and writes beside the table: the classifier's predictions pooled
over runs, one JSON row per run; the mode list with the runtime among the adaptive modes; and no
terrain catalog read when the nav modules are imported."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np

from vinet_lightning.control.scheduler import SchedulerSettings
from vinet_lightning.control.tracking import TrackingError
from vinet_lightning.nav.course import Course, CourseResult, Mode, RunRecord, default_modes
from vinet_lightning.nav.course_summary import classifier_lines, run_rows
from vinet_lightning.terrains import default_catalog


def _run(mode: str, seed: int, classifier: dict) -> RunRecord:
    err = TrackingError(overall=0.02, longitudinal=0.01, lateral=0.015, samples=10)
    return RunRecord(
        mode,
        "straight",
        seed,
        err,
        2,
        1,
        0,
        3,
        {},
        np.zeros(2),
        np.zeros((2, 2)),
        ["mulch", "soil"],
        classifier,
    )


def _vinet(n: int, agree: float, ms: float, by: dict) -> dict:
    return {
        "predictions": n,
        "skipped": {"no_imu": 1},
        "agreement": agree,
        "infer_ms_median": ms,
        "by_terrain": by,
    }


def _result(runs: list[RunRecord]) -> CourseResult:
    return CourseResult(Course(name="c", world="w", references={}), runs, {})


def test_vinet_predictions_are_pooled_over_runs():
    res = _result(
        [
            _run("baseline mulch", 0, {}),
            _run("adaptive (VINet)", 0, _vinet(10, 0.8, 4.0, {"soil": {"soil": 6, "mulch": 2}})),
            _run(
                "adaptive (VINet)",
                1,
                _vinet(30, 0.6, 6.0, {"soil": {"soil": 2}, "grass": {"m": 4}}),
            ),
        ]
    )
    lines = classifier_lines(res, {"soil": "soil"}, checkpoint="best.ckpt")
    assert lines[0] == (
        "adaptive (VINet): 40 predictions (20 per run), agreement with the label of the terrain "
        "at the patch centre 0.700; frames without a sample: {'no_imu': 2}; inference median "
        "5.0 ms (best.ckpt)"
    )
    # soil: 8 soil, 2 mulch over both runs; grass: not in the labels, its own name
    assert lines[1].split() == [
        "patch",
        "on",
        "soil",
        "(label",
        "soil",
        ")",
        "10",
        "predictions:",
        "soil",
        "0.80,",
        "mulch",
        "0.20",
    ]
    assert lines[2].endswith("4 predictions: m 1.00") and "(label grass" in lines[2]
    assert len(lines) == 3  # the baseline has no classifier


def test_the_runtime_summary_names_the_bundle():
    rt = {"predictions": 12, "latency": {"step": {"n": 40}}}
    res = _result([_run("adaptive (runtime, b)", 0, rt), _run("adaptive (runtime, b)", 1, rt)])
    assert classifier_lines(res, {}, checkpoint="x.ckpt", bundle="dist/b") == [
        "adaptive (runtime, b): 24 predictions (12 per run) from dist/b"
    ]


def test_run_rows_are_json_with_the_classifier_only_when_there_is_one():
    res = _result([_run("baseline mulch", 0, {}), _run("adaptive (VINet)", 1, _vinet(1, 1, 1, {}))])
    rows = json.loads(json.dumps(run_rows(res)))
    assert [r["mode"] for r in rows] == ["baseline mulch", "adaptive (VINet)"]
    assert rows[0]["overall"] == 0.02 and rows[0]["unknown_predictions"] == 3
    assert "classifier" not in rows[0] and rows[1]["classifier"]["predictions"] == 1


def test_extra_adaptive_modes_come_before_the_baselines(controllers):
    course = Course(name="t", world="mulch_soil_artificial_grass", references={})
    extra = Mode("adaptive (runtime, b)", driver=lambda ref, seed: None)
    modes = default_modes(course, controllers, {}, SchedulerSettings(), ["mulch"], adaptive=[extra])
    assert [m.name for m in modes] == [
        "adaptive (oracle)",
        "adaptive (oracle, no debounce)",
        "adaptive (runtime, b)",
        "baseline mulch",
    ]
    assert Course(name="t", world="w", references={}).baselines == []  # the course file names them


def test_no_terrain_catalog_is_read_at_import():
    code = (
        "import vinet_lightning.terrains as t\n"
        "import vinet_lightning.sim.terrain, vinet_lightning.nav.course, vinet_lightning.nav.plot\n"
        "import vinet_lightning.nav.fit, vinet_lightning.nav.label, vinet_lightning.nav.__main__\n"
        "print(t._load.cache_info().misses)\n"
        "known = t.default_catalog().known\n"
        "print(t._load.cache_info().misses, ','.join(known))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    before, after = out.stdout.split("\n")[:2]
    assert before == "0"
    assert after == "1 " + ",".join(default_catalog().known)  # read when first asked for
