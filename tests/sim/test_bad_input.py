"""Bad input -> one clear ConfigError/UserError naming the file and field and the valid choices."""

from __future__ import annotations

import shutil

import pytest

from vinet_lightning.config import conf_path
from vinet_lightning.errors import ConfigError, UserError
from vinet_lightning.sim.dataset import load_profile
from vinet_lightning.sim.recorder import record
from vinet_lightning.sim.robot import load_robot
from vinet_lightning.sim.terrain import load_terrains
from vinet_lightning.sim.world import load_world


def _one_error(excinfo, *needles: str) -> str:
    """The message is one line and contains every needle."""
    msg = str(excinfo.value)
    assert "\n" not in msg, msg
    for n in needles:
        assert n in msg, (n, msg)
    return msg


def _yaml(tmp_path, name: str, text: str):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_unknown_world_lists_the_valid_worlds():
    with pytest.raises(ConfigError) as e:
        load_world("lava_field")
    _one_error(
        e,
        "unknown world 'lava_field'",
        "valid worlds:",
        "transition",
        "patchwork",
        "field_mulch",
        "field_artificial_grass",
    )
    with pytest.raises(ConfigError, match="valid worlds"):
        record("lava_field", "unused.mcap", duration_s=1.0)


def test_unknown_terrain_in_a_world_names_the_field_and_lists_terrains(tmp_path):
    path = _yaml(
        tmp_path, "w.yaml", "default: concrete\nregions:\n  - {terrain: lava, rect: [0, 1, 0, 1]}\n"
    )
    with pytest.raises(ConfigError) as e:
        load_world(path)
    _one_error(
        e,
        str(path),
        "regions[0].terrain",
        "unknown terrain 'lava'",
        "valid terrains:",
        "black_carpet",
        "smooth_tiles",
        "artificial_grass",
    )
    path = _yaml(tmp_path, "w2.yaml", "default: Grass\n")
    with pytest.raises(ConfigError) as e:
        load_world(path)
    _one_error(e, "default", "'Grass'", "valid terrains:")


def test_unknown_terrain_or_profile_in_a_dataset(tmp_path):
    path = _yaml(
        tmp_path,
        "p.yaml",
        "name: p\ngroups:\n  - {kind: perception, terrains: [grass, sand], duration_s: 1}\n",
    )
    with pytest.raises(ConfigError) as e:
        load_profile(str(path))
    _one_error(e, "groups[0].terrains", "unknown terrain 'sand'", "valid terrains:")
    with pytest.raises(ConfigError) as e:
        load_profile("paper")
    _one_error(e, "unknown dataset profile 'paper'", "valid profiles:", "default", "demo", "test")
    path = _yaml(
        tmp_path,
        "q.yaml",
        "name: q\ngroups:\n  - {kind: perception, terrains: [grass], duration_s: -5}\n",
    )
    with pytest.raises(ConfigError) as e:
        load_profile(str(path))
    _one_error(e, str(path), "duration_s", "> 0")


def test_unknown_driver_lists_the_valid_drivers(tmp_path):
    with pytest.raises(ConfigError) as e:
        record("grass", tmp_path / "x.mcap", duration_s=1.0, driver="teleport")
    _one_error(e, "unknown driver 'teleport'", "valid drivers:", "wander", "excite", "track:line")
    with pytest.raises(ConfigError, match="valid paths: line, circle"):
        record("grass", tmp_path / "x.mcap", duration_s=1.0, driver="track:spiral")
    assert not (tmp_path / "x.mcap").exists()


@pytest.mark.parametrize(
    "loader,name",
    [(load_world, "w.yaml"), (load_robot, "robot.yaml"), (load_terrains, "terrains.yaml")],
)
def test_malformed_yaml_names_the_file_and_line(tmp_path, loader, name):
    path = _yaml(tmp_path, name, "bounds: [0, 1\nstart: {x: 1\n")
    with pytest.raises(ConfigError) as e:
        loader(path)
    _one_error(e, str(path), "malformed YAML", "line ")


@pytest.mark.parametrize(
    "text,field",
    [
        ("rates: {physics_hz: -200.0}", "rates.physics_hz"),
        ("rates: {control_hz: 0}", "rates.control_hz"),
        ("imu: {rate_hz: -1.0}", "imu.rate_hz"),
        ("camera: {rate_hz: -5.0}", "camera.rate_hz"),
        ("imu: {accel_noise_density: -0.1}", "imu.accel_noise_density"),
        ("body: {mass: -7}", "body.mass"),
        ("camera: {frame_rate: 5}", "valid fields"),
    ],
)
def test_impossible_robot_parameters_name_the_field(tmp_path, text, field):
    path = _yaml(tmp_path, "robot.yaml", text + "\n")
    with pytest.raises(ConfigError) as e:
        load_robot(path)
    _one_error(e, str(path), field)


@pytest.mark.parametrize("pitch", [-20.0, 0.0, 12.0])
def test_camera_looking_at_the_sky_is_one_error_naming_pitch(tmp_path, pitch):
    path = _yaml(tmp_path, "robot.yaml", f"camera: {{pitch_deg: {pitch}}}\n")
    with pytest.raises(ConfigError) as e:
        load_robot(path)
    _one_error(e, str(path), "camera.pitch_deg", "horizon or sky", "pitch it further down")


def test_camera_below_the_ground_is_refused(tmp_path):
    path = _yaml(tmp_path, "robot.yaml", "camera: {mount_xyz: [0.1, 0.0, -0.2]}\n")
    with pytest.raises(ConfigError) as e:
        load_robot(path)
    _one_error(e, "camera.mount_xyz", "above the ground")


def _terrains_with(tmp_path, old: str, new: str):
    text = conf_path("sim", "terrains.yaml").read_text()
    assert old in text
    return _yaml(tmp_path, "terrains.yaml", text.replace(old, new, 1))


def test_impossible_terrain_parameters_name_terrain_and_field(tmp_path):
    path = _terrains_with(tmp_path, "rolling_resistance: 0.06", "rolling_resistance: -0.06")
    with pytest.raises(ConfigError) as e:
        load_terrains(path)
    _one_error(e, str(path), "black_carpet", "rolling_resistance", ">= 0")
    path = _terrains_with(tmp_path, "family: blades", "family: feathers")
    with pytest.raises(ConfigError) as e:
        load_terrains(path)
    _one_error(e, "grass", "visual.family", "'feathers'", "'blades'", "'tiles'")
    path = _terrains_with(tmp_path, "level: 30.0", "level: -30.0")
    with pytest.raises(ConfigError) as e:
        load_terrains(path)
    _one_error(e, "concrete", "roughness", "level")


def test_catalogue_missing_a_shared_terrain_is_refused(tmp_path):
    text = conf_path("sim", "terrains.yaml").read_text()
    path = _yaml(tmp_path, "terrains.yaml", text.replace("smooth_tiles:", "shiny_tiles:"))
    with pytest.raises(ConfigError) as e:
        load_terrains(path)
    _one_error(e, "missing terrain(s) smooth_tiles")


def test_impossible_world_geometry(tmp_path):
    path = _yaml(tmp_path, "w.yaml", "default: grass\nbounds: [0, 10, 0, 10]\nstart: [20, 0, 0]\n")
    with pytest.raises(ConfigError) as e:
        load_world(path)
    _one_error(e, str(path), "start", "outside bounds")


def test_bad_duration_is_a_user_error(tmp_path):
    for bad in (-1.0, 0.0, float("nan")):
        with pytest.raises(UserError) as e:
            record("grass", tmp_path / "x.mcap", duration_s=bad, camera=False)
        _one_error(e, "duration_s")
    assert not list(tmp_path.iterdir())


def test_conf_override_folder_is_used_and_checked(tmp_path, monkeypatch):
    """VINET_CONF points at another conf/ (how a user swaps robot.yaml); its errors name it."""
    conf = tmp_path / "conf"
    for part in ("sim", "terrains"):  # the terrain catalogs are read from it too
        shutil.copytree(conf_path(part), conf / part)
    (conf / "sim" / "robot.yaml").write_text("rates: {odom_hz: -50}\n")
    monkeypatch.setenv("VINET_CONF", str(conf))
    with pytest.raises(ConfigError) as e:
        record("grass", tmp_path / "x.mcap", duration_s=1.0)
    _one_error(e, str(conf / "sim" / "robot.yaml"), "rates.odom_hz")
