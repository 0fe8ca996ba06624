"""`nav fit` from real excitation logs: NaN messages dropped and counted, too few pairs refused."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from vinet_lightning.logs.streams import load_streams
from vinet_lightning.nav.__main__ import main
from vinet_lightning.nav.fit import load_controllers, pairs_from_streams


@pytest.fixture(scope="module")
def logs(tmp_path_factory):
    from vinet_lightning.sim.recorder import record

    root = tmp_path_factory.mktemp("excitation")
    record(
        "field_mulch",
        root / "long" / "mulch.mcap",
        12.0,
        seed=3,
        driver="excite",
        camera=False,
        imu=False,
    )
    record(
        "field_mulch",
        root / "short" / "mulch.mcap",
        1.0,
        seed=3,
        driver="excite",
        camera=False,
        imu=False,
    )
    return root


def test_nan_messages_are_dropped_and_counted(logs):
    s = load_streams(logs / "long" / "mulch.mcap", require=("odom", "pwm"))
    clean_u, _ = pairs_from_streams(s)
    odom = s.odom.copy()
    odom[[5, 40, 41], 4] = np.nan  # three odometry twists lost
    pwm = s.pwm.copy()
    pwm[7, 1] = np.inf
    warnings: list[str] = []
    u, p = pairs_from_streams(dataclasses.replace(s, odom=odom, pwm=pwm), warnings=warnings)
    assert np.isfinite(u).all() and np.isfinite(p).all()
    assert len(u) == len(clean_u) - 1  # the pwm message is gone; odom gaps are interpolated over
    assert warnings == [
        "log: 3 /odom message(s) with NaN/inf dropped",
        "log: 1 /pwm message(s) with NaN/inf dropped",
    ]


def test_fit_cli_from_logs_writes_a_loadable_bundle(logs, tmp_path, capsys):
    out = tmp_path / "ctl"
    argv = [
        "fit",
        "--logs",
        str(logs / "long"),
        "--terrains",
        "mulch",
        "--hyperopt-points",
        "100",
        "--restarts",
        "0",
        "--no-torchscript",
        "--out",
        str(out),
        "--quiet",
    ]
    assert main(argv) == 0
    assert "fitted 1 controllers from 1 excitation logs" in capsys.readouterr().out
    ctl = load_controllers(out)["mulch"]
    assert len(ctl.gp.left.x) > 200
    pwm = ctl.gp.pwm(np.array([0.3, 0.0]))
    assert 0.1 < pwm[0] < 1.0 and abs(pwm[0] - pwm[1]) < 0.1  # straight ahead: equal duties
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2 and "--force" in capsys.readouterr().err


def test_too_few_pairs_is_one_clear_error(logs, tmp_path, capsys):
    argv = [
        "fit",
        "--logs",
        str(logs / "short"),
        "--terrains",
        "mulch",
        "--no-torchscript",
        "--out",
        str(tmp_path / "ctl"),
        "--quiet",
    ]
    with pytest.raises(SystemExit) as exc:
        main(argv)
    err = capsys.readouterr().err
    assert exc.value.code == 2 and "mulch, left PWM: only" in err and "longer excitation" in err
