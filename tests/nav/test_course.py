"""Closed-loop courses: adaptive scheduling against single controllers, switches, faults, CLI."""

from __future__ import annotations

import json

import numpy as np
import pytest

from vinet_lightning.control.reference import ReferenceSpec
from vinet_lightning.control.scheduler import SchedulerSettings
from vinet_lightning.errors import ConfigError, UserError
from vinet_lightning.nav.__main__ import main
from vinet_lightning.nav.course import Course, Mode, default_modes, load_course, run_course

WORLD = "mulch_soil_artificial_grass"  # strips: mulch x in [0,4), soil [4,8), artificial grass
# soil as black carpet: the test controllers are black carpet and mulch only
LABELS = {"mulch": "mulch", "soil": "black_carpet", "concrete": "black_carpet"}


def _course(start, **refs) -> Course:
    return Course(name="t", world=WORLD, start=start, seeds=[0], references=refs)


def _by_mode(res):
    return {m: runs[0] for m, runs in res.by_mode().items()}


def test_adaptive_oracle_beats_the_wrong_single_controller(controllers):
    course = _course((0.3, 0.0, 0.0), lane=ReferenceSpec("lane_change", length=3.2, offset=0.6))
    modes = default_modes(course, controllers, LABELS, SchedulerSettings(), ["black_carpet"])
    res = run_course(course, controllers, [modes[0], modes[2]], LABELS)
    runs = _by_mode(res)
    ada, carpet = runs["adaptive (oracle)"], runs["baseline black_carpet"]
    # measured: about 5 mm vs 29 mm overall on mulch
    assert ada.error.overall < 0.5 * carpet.error.overall
    assert ada.error.lateral < carpet.error.lateral
    assert ada.switches == ada.ideal_switches == 1  # fallback carpet → mulch, once
    assert ada.active[-1] == "mulch"


def test_debouncing_removes_chattering_at_a_transition(controllers):
    course = _course((2.5, 0.0, 0.0), cross=ReferenceSpec("straight", length=3.0))
    modes = default_modes(course, controllers, LABELS, SchedulerSettings(), [])
    runs = _by_mode(run_course(course, controllers, modes, LABELS))
    deb, raw = runs["adaptive (oracle)"], runs["adaptive (oracle, no debounce)"]
    assert deb.ideal_switches == raw.ideal_switches == 2  # carpet → mulch → soil (as carpet)
    assert raw.switches > deb.switches + 2  # the patch over the boundary gives mixed answers
    assert deb.switches <= deb.ideal_switches + 1


def test_unknown_and_silent_predictions_are_counted_never_a_crash(controllers):
    course = _course((0.3, 0.0, 0.0), line=ReferenceSpec("straight", length=1.5))

    def broken(seed):  # mulch, then an unknown class, then nothing, then mulch again
        return lambda t, x, y, yaw: "mulch" if t < 1.0 or t >= 4.0 else "lava" if t < 2.0 else None

    mode = Mode(
        "adaptive (broken)", scheduler=SchedulerSettings(fallback="black_carpet"), predictor=broken
    )
    run = run_course(course, controllers, [mode], LABELS).runs[0]
    assert run.unknown == 20  # 1 s of "lava" at the 20 Hz control rate: counted, no vote
    # 20 Hz ticks: mulch at 0.5 s, fallback 1 s after the last valid prediction, mulch again
    assert (run.active[0], run.active[10], run.active[60], run.active[-1]) == (
        "black_carpet",
        "mulch",
        "black_carpet",
        "mulch",
    )
    assert np.isfinite(run.error.overall) and run.error.overall < 0.05


def test_navigate_cli_prints_the_table_and_writes_png_and_json(bundles, tmp_path, capsys):
    course = tmp_path / "short.yaml"
    course.write_text(
        f"world: {WORLD}\nstart: [3.0, 0.0, 0.0]\nseeds: [0]\nbaselines: [black_carpet]\n"
        "references:\n  cross: {shape: straight, length: 2.0}\n",
        encoding="utf-8",
    )
    argv = [
        "navigate",
        "--course",
        str(course),
        "--controllers",
        str(bundles),
        "--labels",
        "paper",
        "--out-dir",
        str(tmp_path / "nav"),
        "--quiet",
    ]
    assert main(argv) == 0
    text = capsys.readouterr().out
    for row in ("adaptive (oracle)", "adaptive (oracle, no debounce)", "baseline black_carpet"):
        assert row in text
    png = (tmp_path / "nav" / "short.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 10_000
    rows = json.loads((tmp_path / "nav" / "short.json").read_text())["runs"]
    assert len(rows) == 3 and all(r["overall"] > 0 for r in rows)
    # paper labels soil as soil, which is not among these controllers: counted as unknown
    assert rows[0]["unknown_predictions"] > 0
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2 and "--force" in capsys.readouterr().err


def test_course_mistakes_are_clear_errors(controllers, tmp_path):
    with pytest.raises(ConfigError, match=r"valid: (.*, )?mulch_soil_artificial_grass"):
        load_course("nope")
    assert load_course("mulch_soil_artificial_grass").world == WORLD
    far = _course((0.0, 0.0, 0.0), far=ReferenceSpec("straight", length=30.0))
    with pytest.raises(UserError, match="leaves the world's bounds"):
        run_course(far, controllers, [Mode("b", fixed="mulch")], LABELS)
    bad = tmp_path / "bad.yaml"
    bad.write_text(f"world: {WORLD}\nreferences:\n  a: {{shape: spiral}}\n", encoding="utf-8")
    with pytest.raises(ConfigError, match=r"bad\.yaml"):
        load_course(bad)
