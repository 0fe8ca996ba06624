"""conf/control loads into typed settings; a controller bundle round-trips without pickle."""

from __future__ import annotations

import json

import numpy as np
import pytest

from vinet_lightning.control.controller import TerrainController
from vinet_lightning.control.gp import GPSettings
from vinet_lightning.control.settings import (
    load_gp_settings,
    load_nmpc_settings,
    load_scheduler_settings,
)
from vinet_lightning.control.terrain_gp import TerrainGP
from vinet_lightning.errors import ConfigError, UserError


def test_every_control_config_loads():
    assert load_nmpc_settings("mulch").rd != load_nmpc_settings("black_carpet").rd
    assert load_nmpc_settings("not_a_terrain") == load_nmpc_settings("black_carpet")
    assert load_gp_settings().min_points >= 3
    assert load_scheduler_settings(min_votes=1, window=1).window == 1


def test_bad_config_names_the_file_and_field(tmp_path):
    f = tmp_path / "nmpc.yaml"
    f.write_text("default: {horizon: 10}\nterrains: {mulch: {qq: [1, 2, 3]}}\n")
    with pytest.raises(ConfigError, match=r"nmpc\.yaml:terrains\.mulch: unknown field\(s\) qq"):
        load_nmpc_settings("mulch", f)
    f.write_text("default: {horizon: 1}\n")
    with pytest.raises(ConfigError, match="horizon must be"):
        load_nmpc_settings("mulch", f)


def test_controller_bundle_round_trip(tmp_path):
    rng = np.random.default_rng(0)
    u = np.stack([rng.uniform(-0.4, 0.4, 80), rng.uniform(-1.0, 1.0, 80)], 1)
    pwm = np.stack([1.3 * u[:, 0] - 0.3 * u[:, 1], 1.3 * u[:, 0] + 0.3 * u[:, 1]], 1)
    gp = TerrainGP.fit("grass", u, pwm, GPSettings(restarts=0, hyperopt_points=80))
    ctl = TerrainController.build("grass", gp, load_nmpc_settings("grass"))
    ctl.save(tmp_path / "grass")
    files = sorted(p.name for p in (tmp_path / "grass").iterdir())
    assert files == [
        "gp.json",
        "gp.npz",
        "gp.pt",
        "gp_casadi.casadi",
        "manifest.json",
        "nmpc.casadi",
        "nmpc.json",
    ]
    assert json.loads((tmp_path / "grass" / "nmpc.json").read_text())["rd"] == [3.0, 1.0]
    back = TerrainController.load(tmp_path / "grass")
    n = ctl.nmpc.settings.horizon
    x_ref = np.stack([0.015 * np.arange(1, n + 1), np.zeros(n), np.zeros(n)], 1)
    u_ref = np.tile([0.3, 0.0], (n, 1))
    a, ra = ctl.command(np.zeros(3), x_ref, u_ref)
    b, rb = back.command(np.zeros(3), x_ref, u_ref)
    assert ra.status == rb.status == "ok"
    np.testing.assert_allclose(a, b, atol=1e-9)
    assert a[0] > 0 and a[1] > 0  # forward: both tracks push
    with pytest.raises(UserError, match="not a controller directory"):
        TerrainController.load(tmp_path)
