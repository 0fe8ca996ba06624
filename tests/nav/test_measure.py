"""nav fit measures each controller's tracking RMSE on its own terrain (real GP fits, real casadi
NMPC in the simulator) into controllers.json; the demo policy's RMSE rule then holds."""

from __future__ import annotations

import json

from vinet_lightning.config import conf_path
from vinet_lightning.nav.__main__ import main
from vinet_lightning.registry.policy import evaluate, load_policy

FIT = ["fit", "--duration", "30", "--hyperopt-points", "150", "--restarts", "0",
       "--no-torchscript", "--quiet", "--force"]  # fmt: skip


def _rules():
    return load_policy(conf_path("registry", "demo_policy.yaml")).aliases["champion"]


def test_fit_measures_tracking_and_the_demo_policy_checks_it(tmp_path, capsys):
    out = tmp_path / "ctl"
    main([*FIT, "--terrains", "black_carpet", "mulch", "--out", str(out), "--measure", "straight"])
    printed = capsys.readouterr().out
    assert "black_carpet  tracking RMSE on black_carpet:" in printed
    index = json.loads((out / "controllers.json").read_text())
    rmse, how = index["tracking_rmse"], index["tracking_measured"]
    assert set(rmse) == {"black_carpet", "mulch"}
    for t, v in rmse.items():
        assert 0 < v < 0.05, (t, v)  # a controller on its own terrain tracks within centimetres
        m = how[t]
        assert m["source"] == "simulator" and m["world"] == f"field_{t}"
        assert m["references"]["straight"]["shape"] == "straight" and m["seeds"] == [0]
        assert m["samples"] > 100 and m["overall"] == v and len(m["commit"]) == 40
    rules = _rules()
    assert rules.tracking_rmse_max_m is not None
    metrics = {"val/acc": 0.5, "test/acc_unknown": 0.5, "test/majority_baseline": 0.4}
    checks = evaluate(rules, metrics, ["black_carpet", "mulch"], list(rmse), rmse)
    assert [c for c in checks if "tracking RMSE" in c.rule] and all(c.ok for c in checks), checks
    # a tighter bound fails on the measured value, not on a missing one
    tight = type(rules)(tracking_rmse_max_m=min(rmse.values()) / 2)
    assert any(c.ok is False for c in evaluate(tight, {}, [], list(rmse), rmse))

    # refitting one controller drops its (now stale) measurement and keeps the other's
    main([*FIT, "--terrains", "mulch", "--out", str(out), "--measure"])
    index = json.loads((out / "controllers.json").read_text())
    assert set(index["tracking_rmse"]) == {"black_carpet"}
    assert set(index["tracking_measured"]) == {"black_carpet"}
    checks = evaluate(rules, metrics, [], ["black_carpet", "mulch"], index["tracking_rmse"])
    assert [c.ok for c in checks if c.rule.startswith("tracking RMSE of mulch")] == [None]


def test_unknown_measure_reference_is_one_clear_error_before_fitting(tmp_path, capsys):
    import pytest

    with pytest.raises(SystemExit) as exc:
        main([*FIT, "--terrains", "mulch", "--out", str(tmp_path / "c"), "--measure", "zigzag"])
    assert exc.value.code == 2
    assert "--measure zigzag: not in conf/control/references.yaml" in capsys.readouterr().err
    assert not (tmp_path / "c").exists()  # nothing fitted, nothing written


def test_measured_from_held_out_tracking_logs_like_the_simulator(bundles, controllers, tmp_path):
    """A real robot's way: tracking logs of each controller on its own terrain (here recorded in
    the simulator with the same controllers) give the same RMSE as the simulator's own runs."""
    import shutil

    import pytest

    from vinet_lightning.control.reference import ReferenceSpec, make_reference
    from vinet_lightning.nav.driver import TrackingDriver
    from vinet_lightning.nav.label import measure_from_logs, own_terrain_tracking
    from vinet_lightning.sim.recorder import record

    spec = {"lane": ReferenceSpec("lane_change", length=3.0, offset=0.4)}
    ref = make_reference(spec["lane"], "lane")
    runs = [("black_carpet", "black_carpet"), ("mulch", "black_carpet")]  # (controller, field)
    logs = []
    for ctl, field in runs:
        drv = TrackingDriver(controllers, ref, fixed=ctl)
        logs.append(
            record(
                f"field_{field}",
                tmp_path / f"{ctl}_on_{field}.mcap",
                ref.duration + 1.0,
                seed=0,
                driver=drv,
                camera=False,
                imu=False,
                start_pose=ref.start_pose(),
            ).path
        )
    out = tmp_path / "ctl"
    shutil.copytree(bundles, out)
    found = measure_from_logs(out, list(controllers), logs)
    assert set(found) == {"black_carpet"}  # mulch drove only on black carpet: not its own terrain
    index = json.loads((out / "controllers.json").read_text())
    assert set(index["tracking_rmse"]) == {"black_carpet"}
    how = index["tracking_measured"]["black_carpet"]
    assert how["source"] == "logs" and how["logs"] == [str(p) for p in logs]
    sim = own_terrain_tracking({"black_carpet": controllers["black_carpet"]}, spec)
    assert found["black_carpet"].overall == pytest.approx(
        sim.evidence["black_carpet"]["black_carpet"].overall, rel=0.3, abs=0.004
    )
    # the CLI: nav fit --tracking-logs measures from the logs, not the simulator
    cli_out = tmp_path / "cli"
    main(
        [
            *FIT,
            "--terrains",
            "black_carpet",
            "--out",
            str(cli_out),
            "--tracking-logs",
            *map(str, logs),
        ]
    )
    index = json.loads((cli_out / "controllers.json").read_text())
    assert index["tracking_measured"]["black_carpet"]["source"] == "logs"
