"""Materials: the two maps are monotone where material.py says so, coupling conditions do what
they claim, sampled catalogs are reproducible, and `authored` reproduces today's logs."""

from __future__ import annotations

import hashlib
from dataclasses import replace

import numpy as np
import pytest
import yaml

from conftest import ConstantPwm
from vinet_lightning.errors import ConfigError, UserError
from vinet_lightning.sim.catalog import write_catalog
from vinet_lightning.sim.dataset import load_profile, log_terrains, plan_logs, record_dataset
from vinet_lightning.sim.material import (
    Material,
    load_material,
    load_prior,
    material_physical,
    material_visual,
    mixed_material,
)
from vinet_lightning.sim.simulator import rollout
from vinet_lightning.sim.terrain import load_terrains
from vinet_lightning.sim.texture import make_texture


def _m(**kw) -> Material:
    base = dict(structure="cohesive_clods", element_size_m=0.03, looseness=0.4, moisture=0.3)
    return Material(**{**base, **kw})


def _albedo(vis) -> float:
    return float(np.asarray(vis.colors, float).mean())


@pytest.mark.parametrize("structure", ["cohesive_clods", "loose_organic", "vegetation", "pile"])
def test_physics_map_is_monotone(structure):
    kw = dict(
        structure=structure,
        veg_height_m=0.05 if structure == "vegetation" else 0.0,
        veg_density=0.7 if structure == "vegetation" else 0.0,
    )
    grid = np.linspace(0.0, 1.0, 6)
    ph = [material_physical(_m(looseness=x, **kw)) for x in grid]
    for name in ("rolling_resistance", "slip", "slip_gain", "deadband", "compliance"):
        vals = [getattr(p, name) for p in ph]
        assert np.all(np.diff(vals) >= 0) and vals[-1] > vals[0], (name, vals)
    pol = [material_physical(_m(polish=x, **kw)) for x in grid]
    mu = [p.turning_resistance for p in pol]
    assert np.all(np.diff(mu) < 0)  # polish lowers lateral friction ...
    assert np.all(np.diff([p.icr_expansion for p in pol]) < 0)  # ... and the ICR spread
    assert np.all(np.diff([p.roughness.level for p in pol]) <= 0)
    wet = [material_physical(_m(moisture=x, **kw)) for x in grid]
    assert np.all(np.diff([p.turning_resistance for p in wet]) < 0)
    assert np.all(np.diff([p.rolling_resistance for p in wet]) > 0)
    sizes = np.linspace(0.01, 0.06, 6)
    rough = [material_physical(_m(element_size_m=d, **kw)).roughness for d in sizes]
    assert np.all(np.diff([r.level for r in rough]) > 0)  # bigger elements, rougher ground
    assert np.all(np.diff([r.n_max for r in rough]) <= 0)  # upper wavenumber ~ 1 / (2 d)


def test_clay_slips_more_when_wet_and_hard_ground_does_not_sink():
    clay = [material_physical(_m(moisture=x)).slip for x in (0.0, 0.5, 0.9)]
    assert clay[0] < clay[1] < clay[2]
    hard = material_physical(Material("bound_aggregate", 0.01, 0.0))
    assert hard.rolling_resistance == pytest.approx(0.02) and hard.compliance == 0.0


def test_texture_map_is_monotone():
    sizes = np.linspace(0.01, 0.06, 5)
    assert np.all(np.diff([material_visual(_m(element_size_m=d)).scale_m for d in sizes]) > 0)
    wet = [_albedo(material_visual(_m(moisture=x))) for x in np.linspace(0, 0.9, 5)]
    assert np.all(np.diff(wet) < 0) and wet[-1] < 0.7 * wet[0]  # wet ground about halves
    gl = [material_visual(_m(polish=x)).variation for x in np.linspace(0, 1, 5)]
    assert np.all(np.diff(gl) < 0)
    grass = [
        material_visual(Material("vegetation", 0.01, 0.3, veg_height_m=h, veg_density=0.8))
        for h in (0.02, 0.06, 0.12)
    ]
    assert np.all(np.diff([v.scale_m for v in grass]) > 0)
    assert material_visual(Material("bound_aggregate", 0.08, 0.05)).family == "stones"
    assert material_visual(Material("bound_aggregate", 0.01, 0.05)).family == "noise"


def test_hue_and_brightness_are_nuisances():
    a = _m(hue_deg=0.0, brightness=1.0)
    b = _m(hue_deg=15.0, brightness=1.2)
    assert material_physical(a) == material_physical(b)
    assert material_visual(a).colors != material_visual(b).colors


def test_roughness_costs_traction_on_rough_ground_only():
    cat = load_terrains()
    rocky = cat["m_rocky_surface"]
    assert rocky.physical.vibration_slip > 0.1 > cat["m_black_carpet"].physical.vibration_slip
    assert all(t.physical.vibration_slip == 0.0 for t in cat.values() if t.material is None)
    flat = replace(rocky, physical=replace(rocky.physical, vibration_slip=0.0))
    from vinet_lightning.sim.world import load_world

    def speed(t):
        world = load_world("field_m_rocky_surface", terrains={**cat, "m_rocky_surface": t})
        return rollout(world, ConstantPwm(0.8, 0.8), 2.0).twist[-10:, 0].mean()

    v_rough, v_flat = speed(rocky), speed(flat)
    assert v_rough < 0.97 * v_flat, (v_rough, v_flat)


def test_bad_material_is_one_error_naming_the_field():
    with pytest.raises(ConfigError, match=r"m.yaml: looseness = 0.9 is outside the prior's range"):
        load_material(
            dict(structure="bound_aggregate", element_size_m=0.01, looseness=0.9), "m.yaml"
        )
    with pytest.raises(ConfigError, match=r"structure: unknown structure 'lava'.*valid: pile"):
        load_material(dict(structure="lava", element_size_m=0.01, looseness=0.1), "m.yaml")


def _profile(tmp_path, **fields):
    data = {
        "name": "p",
        "seed": 4,
        "groups": [
            {
                "kind": "perception",
                "duration_s": 1.0,
                "terrains": ["m_concrete", "m_grass", "m_soil"],
            }
        ],
        **fields,
    }
    path = tmp_path / "p.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def test_bad_profile_fields_are_one_error_and_nothing_is_written(tmp_path):
    for fields, msg in (
        ({"coupling": "material", "rho": 1.5}, "rho: must be in [0, 1], got 1.5"),
        ({"coupling": "glued"}, "coupling: 'glued' is not one of authored, material, permuted"),
        ({"appearance": "daily"}, "appearance: 'daily' is not one of fixed, per_log"),
    ):
        with pytest.raises(ConfigError) as e:
            record_dataset(load_profile(str(_profile(tmp_path, **fields))), tmp_path / "out")
        assert "p.yaml" in str(e.value) and msg in str(e.value)
        assert not (tmp_path / "out").exists()
    authored = _profile(tmp_path, coupling="material")
    authored.write_text(authored.read_text().replace("m_concrete", "concrete"))
    with pytest.raises(
        ConfigError, match=r"coupling: `material` needs material terrains.*concrete"
    ):
        load_profile(str(authored))
    bad = tmp_path / "cat.yaml"
    bad.write_text(yaml.safe_dump({"name": "c", "known": ["m_soil", "basalt"], "unknown": []}))
    with pytest.raises(ConfigError, match=r"p.yaml: catalog: .*names basalt, which the simulator"):
        load_profile(str(_profile(tmp_path, catalog=str(bad))))


def test_permuted_keeps_the_marginals_and_breaks_every_link(tmp_path):
    spec = plan_logs(load_profile(str(_profile(tmp_path, coupling="permuted"))))[0]
    base, looks = load_terrains(), log_terrains(spec)
    own = [base[n].visual for n in spec.pool]
    new = [looks[n].visual for n in spec.pool]
    assert sorted(map(repr, own)) == sorted(map(repr, new))  # same looks, reassigned
    assert all(a != b for a, b in zip(own, new))
    assert all(looks[n].physical == base[n].physical for n in spec.pool)


def test_rho_mixes_the_look_and_never_the_physics(tmp_path):
    m = load_terrains()["m_soil"].material
    assert mixed_material(m, 1.0, 0, "m_soil") == m
    wet = replace(m, moisture=0.9, looseness=0.7)
    at0 = [material_visual(mixed_material(x, 0.0, 0, "m_soil")) for x in (m, wet)]
    assert at0[0] == at0[1]  # rho 0: the look says nothing about the material
    at1 = [material_visual(mixed_material(x, 1.0, 0, "m_soil")) for x in (m, wet)]
    assert at1[0] != at1[1]
    for rho in (0.0, 0.5, 1.0):
        spec = plan_logs(load_profile(str(_profile(tmp_path, coupling="material", rho=rho))))[0]
        looks = log_terrains(spec)
        assert looks["m_soil"].physical == load_terrains()["m_soil"].physical
    with pytest.raises(ConfigError, match="rho"):
        mixed_material(m, -0.1, 0, "m_soil")


def test_per_log_appearance_varies_between_logs_and_repeats_per_seed(tmp_path):
    prof = load_profile(str(_profile(tmp_path, appearance="per_log")), seed=10)
    prof = replace(prof, groups=[replace(prof.groups[0], count=2)])
    a, b = plan_logs(prof)[:2]
    assert log_terrains(a)["m_grass"].visual != log_terrains(b)["m_grass"].visual
    assert log_terrains(a)["m_grass"].visual == log_terrains(a)["m_grass"].visual
    res = load_terrains()["m_grass"].visual
    tex = make_texture(log_terrains(a)["m_grass"].visual, 64, 0.005, np.random.default_rng(0))
    assert tex.shape == (64, 64, 3) and log_terrains(a)["m_grass"].visual.family == res.family


def test_same_seed_same_catalog_bytes(tmp_path):
    p1 = write_catalog(7, 4, 3, conf=tmp_path / "a")
    p2 = write_catalog(7, 4, 3, conf=tmp_path / "b")
    for x, y in zip(p1, p2):
        assert x.read_bytes() == y.read_bytes()
    other = write_catalog(8, 4, 3, conf=tmp_path / "c")
    assert other[1].read_text() != p1[1].read_text().replace("s7", "s8")
    cat = yaml.safe_load(p1[0].read_text())
    assert len(cat["known"]) == 4 and len(cat["unknown"]) == 3
    structures = [n.split("_", 2)[2] for n in cat["known"]]
    assert len(set(structures)) == 4  # the navigation classes differ in structure
    mats = yaml.safe_load(p1[1].read_text())["materials"]
    prior = load_prior()
    for n, spec in mats.items():
        load_material(spec, n, prior)  # inside the prior
    with pytest.raises(UserError, match="exists"):
        write_catalog(7, 4, 3, conf=tmp_path / "a")
    with pytest.raises(ConfigError, match="--known"):
        write_catalog(9, 1, 3, conf=tmp_path / "d")
    assert not (tmp_path / "d").exists()


# sha256 of the logs of `sim dataset --profile test` recorded before materials existed
# (commit 5428c04): `authored` with the new physics off must reproduce them byte for byte.
# The bytes depend on the CPU's floating-point paths (numpy dispatches its SIMD maths by CPU
# feature, and the last bits differ), so each log has one digest per kind of machine that
# 5428c04's recorder ran on: the first from the host that wrote the test (its CPU not recorded),
# the second from an AMD EPYC without AVX-512 (numpy 2.4.6), recorded on 2026-12-17 with
# `git worktree add /tmp/old 5428c04; PYTHONPATH=/tmp/old/src python -m vinet_lightning.sim
# dataset --profile test --out DIR` (the current code gives the same bytes there).
TODAY = {
    "perception/field_concrete_s0000.mcap": (
        "d389020d66a90c4722b6504ad211ec06eeaa0fbad2cc371a01103e8971ebd27c",
        "1c690bf041ae5e94dee5bf725ce64949b54c7519e691aeb78e36bb7277ae741e",
    ),
    "excitation/field_grass_s0002.mcap": (
        "0ccc5343a0982e7a0b77369871323fec27d26e57e3d979c78bf17dd3830c69f0",
        "50b440681d80efb667b80d8c450edaef5d5d38ced3b0915c82c8443621787d0c",
    ),
}


def test_authored_reproduces_todays_logs_byte_for_byte(tmp_path):
    prof = load_profile("test", coupling="authored")
    keep = [g for g in prof.groups if g.terrains in (["concrete", "mulch"], ["grass"])]
    prof = replace(prof, groups=[replace(keep[0], terrains=["concrete"]), *keep[1:]])
    # seeds: concrete gets seed 0 as before; grass was log 2 (seed 2) -> shift the base seed
    from vinet_lightning.sim.dataset import _record_one

    specs = {s.rel_path: s for s in plan_logs(prof)}
    grass = replace(
        specs.pop("excitation/field_grass_s0001.mcap"),
        seed=2,
        rel_path="excitation/field_grass_s0002.mcap",
    )
    machine = set()  # which machine's digests matched: every log must match the same one
    for spec in [*specs.values(), grass]:
        assert not spec.restyled
        _record_one(spec, str(tmp_path))
        digest = hashlib.sha256((tmp_path / spec.rel_path).read_bytes()).hexdigest()
        assert digest in TODAY[spec.rel_path], spec.rel_path
        machine.add(TODAY[spec.rel_path].index(digest))
    assert len(machine) == 1, "the logs match recordings of different machines"


def test_cli_refuses_bad_coupling_and_bad_catalog_in_one_line(tmp_path, capsys):
    from vinet_lightning.sim.__main__ import main

    out = tmp_path / "ds"
    for argv, needle in (
        (["--coupling", "material", "--rho", "2"], "rho: must be in [0, 1], got 2.0"),
        (["--coupling", "material"], "coupling: `material` needs material terrains"),
        (["--catalog", "no_such_catalog"], "terrain catalog 'no_such_catalog'"),
    ):
        with pytest.raises(SystemExit) as e:
            main(["dataset", "--profile", "test", "--out", str(out), *argv])
        err = capsys.readouterr().err.strip()
        assert e.value.code == 2 and needle in err and err.count("\n") == 0, err
        assert not out.exists()
    with pytest.raises(SystemExit) as e:
        main(["catalog", "--seed", "1", "--known", "20", "--conf", str(tmp_path / "c")])
    assert e.value.code == 2 and "--known: need 2..8" in capsys.readouterr().err
    assert not (tmp_path / "c").exists()


def test_material_log_same_seed_same_bytes(tmp_path):
    from vinet_lightning.sim.dataset import _record_one

    prof = load_profile("demo")
    spec = next(s for s in plan_logs(prof) if s.world == "field_m_grass")
    spec = replace(spec, duration_s=1.0)
    assert spec.restyled and spec.coupling == "material" and spec.appearance == "per_log"
    for root in ("a", "b"):
        _record_one(spec, str(tmp_path / root))
    a, b = ((tmp_path / r / spec.rel_path).read_bytes() for r in ("a", "b"))
    assert a == b
    other = replace(spec, seed=spec.seed + 1)
    _record_one(other, str(tmp_path / "c"))
    assert (tmp_path / "c" / other.rel_path).read_bytes() != a
