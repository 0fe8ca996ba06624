"""The runtime's inputs equal the training pipeline's: replaying a log gives, for every frame,
the patch and IMU+PWM window that ``process_log`` caches with the checkpoint's own preprocessing
(its pairing replaced by ``same_time``, the only one the robot can compute; the bundle says so),
bit for bit; the bundle's perception gives eager PyTorch's probabilities on the same inputs."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from bundle_fixtures import cls5_fit_args
from vinet_lightning.preprocess.samples import process_log
from vinet_lightning.runtime.replay import replay


@pytest.fixture(scope="module")
def ckpt_spec(trained):
    """The ModelDescription the checkpoint itself carries (written at fit)."""
    from vinet_lightning.artifacts.checkpoint_dict import (
        description_from_checkpoint,
        read_checkpoint_dict,
    )

    return description_from_checkpoint(read_checkpoint_dict(trained[1]), "checkpoint")


def test_replayed_samples_are_bit_identical_to_process_log(robot_bundle, log, settings, ckpt_spec):
    from vinet_lightning.preprocess.settings import prep_config_from_resolved, settings_diff

    trained = prep_config_from_resolved(ckpt_spec.preprocessing, "checkpoint prep")
    assert trained.imu_filter == "causal"
    # the robot computes the training's preprocessing except the pairing: same_time
    diff = settings_diff(ckpt_spec.preprocessing, robot_bundle.prep.resolved(), skip=("code",))
    assert set(diff) <= {"pairing.mode"}
    assert robot_bundle.prep.pairing.mode == "same_time"
    res = replay(robot_bundle, log, settings, say=None, keep_samples=True)
    at_run_time = dataclasses.replace(
        trained, pairing=dataclasses.replace(trained.pairing, mode="same_time")
    )
    ls = process_log(log, at_run_time)
    assert len(ls.index) > 20
    got = {s.t: s for s in res.loop.samples}
    assert set(got) == set(ls.index["t"].tolist())  # the same frames give samples
    for i, row in enumerate(ls.index):
        s = got[float(row["t"])]
        assert s.patch.dtype == np.uint8 and s.imu.dtype == np.float32
        assert s.imu.shape == (ckpt_spec.window, ckpt_spec.imu_channels)
        assert np.array_equal(s.patch, ls.images[row["img"]])
        assert np.array_equal(s.imu, ls.imu[i])
    # one prediction per sample, each a distribution over the bundle's classes
    assert res.loop.events.counts["predictions"] == len(ls.index)
    assert len(res.steps) == int((res.steps[-1].t - res.steps[0].t) * 20 + 1.5)


def test_the_spec_travels_identically_and_the_skew_is_noted(robot_bundle, ckpt_spec):
    """One spec: the checkpoint's is the manifest's; the manifest's inputs are derived from it;
    a `nearest`-trained model's bundle notes that the robot pairs `same_time`."""
    man = robot_bundle.manifest
    assert man.description == robot_bundle.spec == ckpt_spec
    layout = man.description.input_layout()
    assert layout["imu"]["shape"] == [-1, ckpt_spec.window, ckpt_spec.imu_channels]
    assert ckpt_spec.pairing == "nearest"  # what cls5 trains with
    assert man.pairing_note == ckpt_spec.skew_note("same_time") is not None
    assert any("pairing: nearest" in n for n in man.notes)
    assert any("pairing: nearest" in n for n in robot_bundle.notes)


def test_the_bundles_backend_matches_eager(robot_bundle):
    """The bundle's parity inputs (raw uint8 patches, raw IMU windows) through the one Perception
    on the bundle's format (TorchScript, the default build) give the eager model's probabilities
    (stored at build) to 1e-5; the other backends: tests/runtime/test_backends.py."""
    from vinet_lightning.perception import Perception

    backend = "torchscript"
    man = robot_bundle.manifest
    ref = np.load(robot_bundle.bundle.path("perception/parity.npz"))
    formats = {k: robot_bundle.bundle.path(v) for k, v in man.formats.items()}
    per = Perception.from_files(man.description, formats, backend)
    got = per.predict(ref["image"], ref["imu"])
    assert got.shape == ref["probabilities"].shape
    np.testing.assert_allclose(got, ref["probabilities"], atol=1e-5, rtol=0)
    one = per(0.0, ref["image"][0], ref["imu"][0])  # the robot's batch of one
    np.testing.assert_allclose(one.probabilities, ref["probabilities"][0], atol=1e-5, rtol=0)
    assert one.terrain == robot_bundle.class_names[int(np.argmax(ref["probabilities"][0]))]


@pytest.mark.slow
def test_changing_d_in_the_preprocessing_changes_model_checkpoint_manifest_and_runtime(
    trained, ckpt_spec, tmp_path
):
    """One value, one place: the bundle fixture's fit with D = 40 written only in the
    preprocessing YAML gives a network, a checkpoint, a manifest layout and a run-time window
    of 40 (conf/model/ says nothing about D)."""
    import yaml

    from vinet_lightning.__main__ import main
    from vinet_lightning.artifacts.checkpoint_dict import (
        description_from_checkpoint,
        read_checkpoint_dict,
    )
    from vinet_lightning.config import conf_path, load_yaml
    from vinet_lightning.preprocess.settings import prep_config_from_resolved
    from vinet_lightning.runtime.imu_window import ImuWindows

    root, ckpt60, _ = trained
    prep = load_yaml(conf_path("data", "default.yaml"))
    prep["window"] = 40
    (tmp_path / "prep40.yaml").write_text(yaml.safe_dump(prep))
    main(
        cls5_fit_args(
            root,
            tmp_path / "runs",
            "--trainer.logger.init_args.tracking_uri",
            f"sqlite:///{tmp_path / 'mlflow.db'}",
            "--data.init_args.prep_config",
            str(tmp_path / "prep40.yaml"),
        )
    )
    raw40 = read_checkpoint_dict(tmp_path / "runs" / "checkpoints" / "best.ckpt")
    raw60 = read_checkpoint_dict(ckpt60)
    spec40 = description_from_checkpoint(raw40, "d40")
    assert (ckpt_spec.window, spec40.window) == (60, 40)
    assert raw40["hyper_parameters"]["net"]["window"] == 40 == spec40.net["window"]
    # the network: the IMU branch's weights follow D, nothing else changes shape
    s40, s60 = raw40["state_dict"], raw60["state_dict"]
    changed = {k for k in s60 if tuple(s60[k].shape) != tuple(s40[k].shape)}
    assert changed and all("imu" in k for k in changed)
    # what deploy writes in the manifest, and what the runtime builds its windows from
    assert spec40.input_layout()["imu"]["shape"] == [-1, 40, 8]
    run_prep = prep_config_from_resolved(spec40.preprocessing, "manifest preprocessing")
    assert run_prep.window == 40
    assert ImuWindows(run_prep, None, spec40.imu_channels - 6).cfg.window == 40
