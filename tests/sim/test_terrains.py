"""The catalogue and the default dataset: appearance and behaviour are independent knobs, and
the paper-sized profile gives ~1,500 {S, u} pairs per known terrain and ~4,900 frames."""

from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import ConstantPwm
from vinet_lightning.sim.dataset import load_profile, plan_logs
from vinet_lightning.sim.recorder import make_driver
from vinet_lightning.sim.robot import load_robot
from vinet_lightning.sim.simulator import rollout
from vinet_lightning.sim.terrain import load_terrains
from vinet_lightning.sim.texture import make_texture
from vinet_lightning.sim.world import load_world
from vinet_lightning.terrains import default_catalog

CATALOG = default_catalog()  # the default terrain names


def authored() -> dict:
    """conf/sim/terrains.yaml's terrains (the catalogue also holds material terrains)."""
    return {n: t for n, t in load_terrains().items() if t.material is None}


# PWM pairs (left, right) that probe speed, turning, deadband and spin behaviour
PROBES = [(0.3, 0.3), (0.6, 0.6), (1.0, 1.0), (0.3, 0.7), (0.2, 0.9), (-0.5, 0.5), (0.8, 0.5)]


@pytest.fixture(scope="module")
def behaviour():
    """Per terrain: the steady [v, w] for every probe, concatenated."""
    return {
        t: np.concatenate([rollout(t, ConstantPwm(*p), 2.5).twist[-10:].mean(0) for p in PROBES])
        for t in authored()
    }


@pytest.fixture(scope="module")
def appearance():
    """Per terrain: mean and spread of each colour channel of its texture."""
    res = load_robot().texture.resolution_m
    out = {}
    for name, t in authored().items():
        px = make_texture(t.visual, 256, res, np.random.default_rng(0)).reshape(-1, 3).astype(float)
        out[name] = np.r_[px.mean(0), px.std(0)]
    return out


def _nearest_known(feat: dict, name: str, rel: bool) -> tuple[str, dict]:
    def dist(a, b):
        d = np.linalg.norm(feat[a] - feat[b])
        return d / np.linalg.norm(feat[b]) if rel else d

    d = {k: dist(name, k) for k in CATALOG.known}
    return min(d, key=d.get), d


def test_catalogue_has_every_shared_name():
    cat = authored()
    assert set(cat) == set(CATALOG.classified) | set(CATALOG.nav_only)
    assert len(cat) == 12


def test_artificial_grass_looks_like_grass_and_behaves_like_carpet(behaviour, appearance):
    looks, d_app = _nearest_known(appearance, "artificial_grass", rel=False)
    acts, d_beh = _nearest_known(behaviour, "artificial_grass", rel=True)
    assert looks == "grass" and acts == "black_carpet", (d_app, d_beh)
    assert d_beh["grass"] > 4 * d_beh["black_carpet"]
    assert d_app["black_carpet"] > 1.5 * d_app["grass"]


def test_green_carpet_looks_unlike_black_carpet_and_behaves_like_it(behaviour, appearance):
    acts, d_beh = _nearest_known(behaviour, "green_carpet", rel=True)
    assert acts == "black_carpet", d_beh
    assert min(v for k, v in d_beh.items() if k != "black_carpet") > 2 * d_beh["black_carpet"]
    looks, d_app = _nearest_known(appearance, "green_carpet", rel=False)
    assert looks != "black_carpet" and d_app["black_carpet"] > 1.5 * d_app[looks], d_app
    r, g, b = appearance["green_carpet"][:3]
    assert g > r + 30 and g > b + 20  # green
    assert appearance["black_carpet"][:3].max() < 60  # dark


def test_every_terrain_behaves_and_looks_distinct_from_every_known_one(behaviour, appearance):
    """No two catalogue entries are copies: each differs from each known terrain in
    behaviour or in appearance (the carpets differ from black carpet in looks)."""
    for name in authored():
        for k in CATALOG.known:
            if k == name:
                continue
            d_beh = np.linalg.norm(behaviour[name] - behaviour[k]) / np.linalg.norm(behaviour[k])
            d_app = np.linalg.norm(appearance[name] - appearance[k])
            assert d_beh > 0.02 or d_app > 40, (name, k, d_beh, d_app)


def test_default_profile_is_paper_sized():
    specs = plan_logs(load_profile("default"))
    robot = load_robot()
    frames: dict[str, int] = {}
    for s in specs:
        if s.kind == "perception" and s.world.startswith("field_") and s.camera:
            n = math.floor(s.duration_s * robot.camera.rate_hz + 1e-9) + 1
            frames[s.world[6:]] = frames.get(s.world[6:], 0) + n
    assert set(frames) == set(CATALOG.classified) | set(CATALOG.nav_only)
    total = sum(frames[t] for t in CATALOG.classified)
    assert 4_500 <= total <= 5_500  # the paper: 4,923 images over 11 terrains
    assert max(frames[t] for t in CATALOG.classified) <= 1.2 * min(
        frames[t] for t in CATALOG.classified
    )
    assert any(s.world in ("transition", "patchwork") for s in specs)
    excited = sorted(s.world[6:] for s in specs if s.kind == "excitation")
    assert excited == sorted(CATALOG.known)


def test_default_excitation_gives_about_1500_pairs_per_known_terrain():
    """Exactly what `dataset --profile default` runs (same driver, seed and duration), physics
    only: ~1,500 {S, u} pairs per known terrain that cover the operating range."""
    robot = load_robot()
    lag = 0.1  # PWM at t paired with the twist at t + lag (nav.fit does the same)
    for s in (s for s in plan_logs(load_profile("default")) if s.kind == "excitation"):
        world = load_world(s.world)
        ro = rollout(world, make_driver(s.driver, robot, world, s.seed), s.duration_s, seed=s.seed)
        pairs = int(np.sum(ro.t + lag <= ro.t[-1]))
        assert 1_500 <= pairs <= 2_500, (s.world, pairs)
        v, w = ro.twist[:, 0], ro.twist[:, 1]
        moving = (np.abs(v) > 0.02) | (np.abs(w) > 0.05)
        assert moving.mean() > 0.9, s.world
        # forward and reverse, slow and fast, both turning directions, spins
        assert v.min() < -0.1 and v.max() > 0.4 and np.mean(v > 0) > 0.7, s.world
        assert w.min() < -0.5 and w.max() > 0.5, s.world
        assert np.ptp(ro.pwm.mean(1)) > 1.0 and np.ptp(ro.pwm[:, 1] - ro.pwm[:, 0]) > 1.2
        # the driver keeps the robot on its field
        assert all(world.contains(x, y, margin=-0.5) for x, y in ro.pose[:, :2])
