"""Faults: stale camera/IMU → hold → conservative controller at reduced speed → safe stop and
back; NaN from the model = a missing prediction; NMPC overrun → shifted plan → safe stop; a
damaged or foreign bundle is refused at start naming the file. Every event counted and logged."""

from __future__ import annotations

import itertools
import json
import shutil

import numpy as np
import pytest

from vinet_lightning.runtime.__main__ import main
from vinet_lightning.runtime.replay import replay


def _modes(steps):
    """The sequence of modes (consecutive repeats collapsed) and each mode's first time."""
    seq = []
    for s in steps:
        if not seq or seq[-1][0] != s.mode:
            seq.append((s.mode, s.t))
    return seq


@pytest.mark.parametrize("sensor", ["camera", "imu"])
def test_stale_sensor_holds_then_falls_back_slowly_then_stops_then_recovers(
    robot_bundle, log, settings, sensor, tmp_path
):
    out = tmp_path / "drill.mcap"
    res = replay(robot_bundle, log, settings, say=None, blackout={sensor: (6.0, 12.0)}, out=out)
    steps, ev = res.steps, res.loop.events
    t0 = steps[0].t
    seq = _modes(steps)
    assert [m for m, _ in seq] == ["normal", "hold", "fallback", "stop", "normal"]
    times = dict(seq[1:4])  # first time of hold, fallback, stop
    assert 6.0 + settings.sensor_timeout_s - 0.4 <= times["hold"] - t0 <= 6.0 + 0.6
    assert times["fallback"] - times["hold"] == pytest.approx(
        settings.fallback_after_s - settings.sensor_timeout_s, abs=0.4
    )
    assert times["stop"] - times["fallback"] == pytest.approx(
        settings.stop_after_s - settings.fallback_after_s, abs=0.11
    )
    before = [s for s in steps if s.t < times["hold"]][-1].active
    hold = [s for s in steps if s.mode == "hold"]
    assert {s.active for s in hold} == {before}  # the last class is held
    fb = [s for s in steps if s.mode == "fallback"]
    assert {s.active for s in fb} == {robot_bundle.scheduler.fallback}
    stop = [s for s in steps if s.mode == "stop"]
    speeds = [abs(s.u[0]) for s in stop]
    assert all(b <= a + 1e-12 for a, b in itertools.pairwise(speeds))  # decelerating
    assert speeds[-1] == 0.0 and stop[-1].pwm == (0.0, 0.0)
    assert all(s.status == "stopped" for s in stop)
    for kind in (
        f"{sensor}_stale",
        "mode_hold",
        "mode_fallback",
        "mode_stop",
        f"{sensor}_recovered",
        "mode_normal",
    ):
        assert ev.counts[kind] == 1, kind
    # the same events are in the output log, with the counts in its metadata
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    with out.open("rb") as fh:
        r = make_reader(fh, decoder_factories=[DecoderFactory()])
        logged = [
            json.loads(m.data)["kind"]
            for *_, m in r.iter_decoded_messages(topics=["/runtime/events"])
        ]
        meta = {m.name: m.metadata for m in r.iter_metadata()}
    assert logged == [e.kind for e in ev.events]
    assert json.loads(meta["runtime"]["counts"]) == dict(ev.counts)


def test_fallback_follows_the_reference_at_reduced_speed(robot_bundle, log, settings):
    res = replay(robot_bundle, log, settings, say=None, blackout={"camera": (6.0, 12.0)})
    fb = [s for s in res.steps if s.mode == "fallback" and s.status == "ok"]
    normal = [s for s in res.steps if s.mode == "normal" and s.status == "ok" and s.t > 3.0]
    v_fb, v_n = np.median([s.u[0] for s in fb]), np.median([s.u[0] for s in normal])
    # the reference's speed is scaled, the recorded robot keeps going: the plan slows down
    assert v_fb < 0.9 * v_n


def _nan_after(model_path, tmp_path, n_good: int):
    """The bundle's model, returning NaN probabilities after its first ``n_good`` calls."""
    import torch

    class NanAfter(torch.nn.Module):
        def __init__(self, inner, n: int) -> None:
            super().__init__()
            self.inner = inner
            self.n = n
            self.calls = 0

        def forward(self, image: torch.Tensor, imu: torch.Tensor) -> torch.Tensor:
            self.calls += 1
            p = self.inner(image, imu)
            if self.calls > self.n:
                p = p * float("nan")
            return p

    path = tmp_path / "nan_model.ts"
    torch.jit.script(NanAfter(torch.jit.load(str(model_path)), n_good)).save(str(path))
    return path


def test_nan_from_the_model_is_a_missing_prediction(robot_bundle, log, settings, tmp_path):
    from vinet_lightning.runtime.perception import Perception

    good = replay(robot_bundle, log, settings, say=None)
    switched = good.loop.scheduler.history
    assert switched, "the real model switches away from the fallback on this log"
    t_switch = switched[0][0]
    n_good = sum(1 for s in good.steps if s.prediction and s.t <= t_switch + 0.5)
    spec = robot_bundle.manifest.description
    nan_model = _nan_after(robot_bundle.model_path, tmp_path, n_good + 3)
    per = Perception.from_files(spec, {"torchscript": nan_model})
    res = replay(robot_bundle, log, settings, say=None, perception=per)
    ev, sched = res.loop.events, res.loop.scheduler
    n_pred = ev.counts["predictions"]
    assert ev.counts["model_nan"] == n_pred - (n_good + 3) > 10
    # NaN predictions cast no vote: the scheduler's timeout brings the fallback back
    assert sched.counts.timeouts == 1
    assert sched.history[-1][1] == robot_bundle.scheduler.fallback
    last_good = [s.t for s in res.steps if s.prediction and s.prediction.terrain][-1]
    t_back = sched.history[-1][0]
    assert t_back - last_good == pytest.approx(robot_bundle.scheduler.timeout_s, abs=0.06)
    assert res.steps[-1].active == robot_bundle.scheduler.fallback
    assert res.steps[-1].mode == "normal"  # sensors are fine: not a sensor fault


def test_nmpc_overrun_uses_the_shifted_plan_then_stops_safely(robot_bundle, log, settings):
    res = replay(robot_bundle, log, settings, say=None, blackout={"nmpc": (8.0, 10.0)})
    t0 = res.steps[0].t
    span = [s for s in res.steps if 8.0 <= s.t - t0 < 10.0]
    st = [s.status for s in span]
    k = robot_bundle.controllers[span[0].active].nmpc.settings.max_shift_steps
    assert st[:k] == ["shifted"] * k and set(st[k:]) == {"safe_stop"}
    # the shifted plan: each step applies the previous plan's next input
    before = [s for s in res.steps if s.t - t0 < 8.0][-1]
    np.testing.assert_allclose(span[0].u, _plan_u(before, res, 1), atol=1e-9)
    v = [abs(s.u[0]) for s in span[k:]]
    assert all(b <= a + 1e-12 for a, b in itertools.pairwise(v)) and v[-1] == 0.0
    after = [s for s in res.steps if s.t - t0 >= 10.2]
    assert after and all(s.status == "ok" for s in after)  # solves again afterwards
    c = res.loop.events.counts
    assert c["nmpc_over_budget"] == len(span)
    assert c["nmpc_shifted"] >= k and c["nmpc_safe_stop"] >= len(span) - k


def _plan_u(step, res, i):
    # the planned inputs are not in StepOutput; recover them from the plan's states (Euler)
    ts = res.loop.ts
    x = step.plan
    v = np.hypot(*(x[i] - x[i - 1])[:2]) / ts
    w = (x[i, 2] - x[i - 1, 2]) / ts
    return np.array([v * np.sign(step.u[0] or 1.0), w])


def _copy(bundle, tmp_path):
    dst = tmp_path / "bundle"
    shutil.copytree(bundle, dst)
    return dst


def test_damaged_bundle_is_refused_naming_the_file(bundle, log, tmp_path, capsys):
    b = _copy(bundle, tmp_path)
    f = b / "controllers" / "concrete" / "nmpc.json"
    f.write_text(f.read_text() + " ")
    with pytest.raises(SystemExit) as e:
        main(["--bundle", str(b), "--replay", str(log)])
    err = capsys.readouterr().err
    assert e.value.code == 2
    assert "controllers/concrete/nmpc.json" in err and "sha256" in err


def test_foreign_schema_and_unlisted_files_are_refused(bundle, log, tmp_path, capsys):
    from vinet_lightning.artifacts.integrity import write_manifest, write_sums

    b = _copy(bundle, tmp_path)
    man = json.loads((b / "manifest.json").read_text())
    write_manifest(b, {**man, "schema": "vinet_bundle/99"})
    write_sums(b)  # checksums made anew: the schema is what fails
    with pytest.raises(SystemExit):
        main(["--bundle", str(b), "--replay", str(log)])
    err = capsys.readouterr().err
    assert "manifest.json" in err and "vinet_bundle/99" in err
    write_manifest(b, man)
    write_sums(b)
    (b / "perception" / "extra.pkl").write_bytes(b"\x80\x04N.")
    with pytest.raises(SystemExit):
        main(["--bundle", str(b), "--replay", str(log)])
    assert "perception/extra.pkl" in capsys.readouterr().err


def test_the_compiled_nmpc_unless_the_portable_one_is_asked_for(bundle):
    """The runtime prefers the bundle's compiled NMPC where it loads (runtime setting
    nmpc_solver: compiled, the default); nmpc_solver: portable keeps casadi's solver, and the
    notes say which runs."""
    from vinet_lightning.errors import ConfigError
    from vinet_lightning.runtime.robot_bundle import open_bundle
    from vinet_lightning.runtime.settings import RuntimeSettings, load_runtime_settings

    assert RuntimeSettings().nmpc_solver == load_runtime_settings().nmpc_solver == "compiled"
    fast = open_bundle(bundle)
    assert all(c.nmpc.compiled for c in fast.controllers.values())
    assert any(n.startswith("NMPC: the compiled solver (daqp") for n in fast.notes)
    plain = open_bundle(bundle, compiled_nmpc=False)
    assert not any(c.nmpc.compiled for c in plain.controllers.values())
    assert any("nmpc_solver: portable" in n for n in plain.notes)
    with pytest.raises(ConfigError, match="nmpc_solver"):
        RuntimeSettings(nmpc_solver="fast")


def test_steps_the_compiled_nmpc_does_not_converge_on_are_counted(
    bundle, log, settings, tmp_path, monkeypatch
):
    """A compiled solver that takes no SQP step (max_iter 0: it only tests the warm start; one
    exact-Hessian step often converges already): the steps it does not converge on are
    solved by the portable solver (not a solver failure) and counted as nmpc_compiled_fallback;
    the portable solver alone counts none."""
    import dataclasses

    from vinet_lightning.control.nmpc_compiled import compile_solver, load_compiled
    from vinet_lightning.runtime.robot_bundle import open_bundle

    monkeypatch.setenv("VINET_NMPC_CACHE", str(tmp_path / "cache"))
    rb = open_bundle(bundle)
    s = next(iter(rb.controllers.values())).nmpc.settings
    stuck = load_compiled(compile_solver(dataclasses.replace(s, max_iter=0), tmp_path).library)
    for c in rb.controllers.values():
        c.nmpc.use_compiled(stuck)
    res = replay(rb, log, settings, say=None)
    c = res.loop.events.counts
    assert c["nmpc_compiled_fallback"] > 0 and "nmpc_solver_failed" not in c
    plain = replay(open_bundle(bundle, compiled_nmpc=False), log, settings, say=None)
    assert "nmpc_compiled_fallback" not in plain.loop.events.counts
