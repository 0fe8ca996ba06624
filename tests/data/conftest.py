"""Tiny logs for the data tests, made once per session: simulator logs (the real recorder, a small
camera) and synthetic logs (striped ground, exact geometry, every bad-input knob)."""

from __future__ import annotations

import dataclasses
import warnings
from pathlib import Path

import pytest

from vinet_lightning.data.settings import PrepConfig, load_prep_config
from vinet_lightning.data.synthetic import SynthLog, write_synthetic_log

# speeds differ per terrain so the PWM statistics of train and test splits differ
DATASET = {
    "black_carpet": 0.30, "concrete": 0.35, "grass": 0.40, "soil": 0.45, "mulch": 0.50,
    "asphalt": 0.60,
}  # fmt: skip


def small_robot():
    """The simulator's robot with a 192 x 108 camera (same optics, renders ~10x faster)."""
    from vinet_lightning.sim import load_robot

    r = load_robot()
    return dataclasses.replace(r, camera=dataclasses.replace(r.camera, width=192, height=108))


@pytest.fixture(scope="session")
def sim_transition(tmp_path_factory) -> Path:
    """12 s straight across the concrete -> grass edge of the `transition` world (x = 0)."""
    from vinet_lightning.sim import record

    out = tmp_path_factory.mktemp("sim") / "transition.mcap"
    record("transition", out, duration_s=12.0, seed=3, driver="track:line", robot=small_robot())
    return out


@pytest.fixture(scope="session")
def synth_dataset(tmp_path_factory) -> Path:
    """Six 12 s single-terrain logs (5 known terrains, 1 unknown)."""
    root = tmp_path_factory.mktemp("synth")
    for k, (name, v) in enumerate(DATASET.items()):
        cfg = SynthLog(duration_s=12.0, v=v, imu_hz=100.0, stripes=[(-1e9, name)], camera_hz=5.0, seed=k,
                       width=128, height=96, fx=88.0)  # fmt: skip
        write_synthetic_log(root / f"{name}.mcap", cfg)
    return root


@pytest.fixture()
def prep(tmp_path) -> PrepConfig:
    """The default preprocessing config with a private cache and no worker processes."""
    return load_prep_config(cache_dir=str(tmp_path / "cache"), workers=1)


@pytest.fixture()
def quiet():
    """Silence LogWarnings a test triggers on purpose (it checks them through LogData/meta)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        yield


@pytest.fixture(scope="session")
def synth_cache(tmp_path_factory, synth_dataset) -> str:
    """The cache folder holding synth_dataset's entries under the default config (built once)."""
    from vinet_lightning.data.cache import build_cache

    cache = str(tmp_path_factory.mktemp("synth_cache"))
    build_cache(synth_dataset, load_prep_config(cache_dir=cache), workers=1, progress=False)
    return cache
