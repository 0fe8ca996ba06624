"""The runtime loop closes the loop in the simulator: live sensors in, its PWM drives the robot."""

from __future__ import annotations

import numpy as np
import pytest

from vinet_lightning.control.reference import ReferenceSpec, make_reference
from vinet_lightning.runtime.sim_driver import RuntimeDriver
from vinet_lightning.sim.simulator import Simulator


def test_runtime_drives_the_simulated_robot_along_the_reference(robot_bundle, settings):
    ref = make_reference(ReferenceSpec("straight", speed=0.3, length=2.0), "straight")
    drv = RuntimeDriver(robot_bundle, settings, ref)
    ro = Simulator("transition", seed=0).run(
        drv, 6.0, start_pose=ref.start_pose(), keep_history=True
    )
    loop = drv.loop
    assert len(drv.steps) == 121  # 6 s at the bundle's 20 Hz
    assert loop.events.counts["predictions"] >= 10  # frames became samples once 2 s of IMU exist
    assert {s.mode for s in drv.steps} == {"normal"}
    assert {s.active for s in drv.steps} <= set(robot_bundle.controllers)
    # the PWM the loop returned moved the robot along the reference
    x_end = ro.history[-1][1]
    want = ref.states(np.array([6.0]))[0, 0]
    assert x_end > 1.0 and abs(x_end - want) < 0.3
    assert all(s.status in ("ok", "shifted") for s in drv.steps)


def test_sim_cli_runs_a_course_file_and_writes_its_log(bundle, tmp_path, capsys):
    from mcap.reader import make_reader

    from vinet_lightning.runtime.__main__ import main

    course = tmp_path / "short.yaml"
    course.write_text(
        "world: transition\nstart: [0.0, 0.0, 0.0]\nsettle_s: 0.5\n"
        "references:\n  line: {shape: straight, speed: 0.3, length: 1.2}\n"
    )
    out = tmp_path / "sim.mcap"
    assert main(["--bundle", str(bundle), "--sim", str(course), "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "course" in text and "tracking RMSE" in text and "p99 ms" in text
    with out.open("rb") as fh:
        topics = [ch.topic for _, ch, _ in make_reader(fh).iter_messages()]
    assert topics.count("/cmd_pwm") > 80 and "/terrain/prediction" in topics
    with pytest.raises(SystemExit) as e:
        main(["--bundle", str(bundle), "--sim", "no_such_course"])
    assert e.value.code == 2 and "unknown course 'no_such_course'" in capsys.readouterr().err
