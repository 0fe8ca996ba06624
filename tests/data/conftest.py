"""Tiny logs for the training-data tests, made once per session: synthetic logs (striped ground,
exact geometry, every bad-input knob) and their cache."""

from __future__ import annotations

import warnings
from pathlib import Path

import pytest

from vinet_lightning.preprocess.settings import PrepConfig, load_prep_config
from vinet_lightning.testing.synthetic_logs import SynthLog, write_synthetic_log

# speeds differ per terrain so the PWM statistics of train and test splits differ
DATASET = {
    "black_carpet": 0.30,
    "concrete": 0.35,
    "grass": 0.40,
    "soil": 0.45,
    "mulch": 0.50,
    "asphalt": 0.60,
}


@pytest.fixture(scope="session")
def synth_dataset(tmp_path_factory) -> Path:
    """Six 12 s single-terrain logs (5 known terrains, 1 unknown)."""
    root = tmp_path_factory.mktemp("synth")
    for k, (name, v) in enumerate(DATASET.items()):
        cfg = SynthLog(
            duration_s=12.0,
            v=v,
            imu_hz=100.0,
            stripes=[(-1e9, name)],
            camera_hz=5.0,
            seed=k,
            width=128,
            height=96,
            fx=88.0,
        )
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
