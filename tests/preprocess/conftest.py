"""Logs for the preprocessing tests: a simulator log made once per session (the real recorder, a
small camera) and the default preprocessing settings with a private cache."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from vinet_lightning.preprocess.settings import PrepConfig, load_prep_config


def small_robot():
    """The simulator's robot with a 192 x 108 camera (same optics, renders ~10x faster)."""
    from vinet_lightning.sim.robot import load_robot

    r = load_robot()
    return dataclasses.replace(r, camera=dataclasses.replace(r.camera, width=192, height=108))


@pytest.fixture(scope="session")
def sim_transition(tmp_path_factory) -> Path:
    """12 s straight across the concrete -> grass edge of the `transition` world (x = 0)."""
    from vinet_lightning.sim.recorder import record

    out = tmp_path_factory.mktemp("sim") / "transition.mcap"
    record("transition", out, duration_s=12.0, seed=3, driver="track:line", robot=small_robot())
    return out


@pytest.fixture()
def prep(tmp_path) -> PrepConfig:
    """The default preprocessing config with a private cache and no worker processes."""
    return load_prep_config(cache_dir=str(tmp_path / "cache"), workers=1)
