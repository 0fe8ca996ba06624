"""A checkpoint trained through VINetDataModule carries its preprocessing settings, and the
run-time predictor (nav/vinet_predictor.py, `navigate --ckpt`) uses them without --prep."""

from __future__ import annotations

import warnings

import pytest
import torch
import yaml

from vinet_lightning.data.datamodule import VINetDataModule
from vinet_lightning.errors import UserError
from vinet_lightning.preprocess.code_digest import code_digest
from vinet_lightning.preprocess.settings import (
    load_prep_config,
    prep_config_from_resolved,
    settings_diff,
)
from vinet_lightning.terrains import default_catalog

KNOWN_TERRAINS = default_catalog().known  # the default catalog's controlled terrains

# every run-time setting away from conf/data/default.yaml (window 40 at 25 Hz: 1.6 s)
TRAINED = {
    "imu_rate_hz": 25.0,
    "window": 40,
    "filter_order": 3,
    "cutoff_ratio": 0.7,
    "rotate_imu_to_base": True,
    "max_imu_gap_s": 0.12,
    "patch": {
        "side_m": 0.45,
        "lookahead_s": 1.8,
        "min_lookahead_m": 0.55,
        "max_lookahead_m": 0.9,
        "min_speed": 0.04,
        "jpeg_reduce": False,
    },
    "pairing": {"mode": "nearest", "max_distance_m": 0.12},
}


@pytest.fixture(scope="module")
def trained(tmp_path_factory, synth_dataset):
    """(checkpoint, datamodule): a tiny VINet fitted 1 step by a Lightning Trainer through a real
    VINetDataModule (real cache of the synthetic logs) under the TRAINED preprocessing."""
    from vinet_lightning.lit.module import VINetModule
    from vinet_lightning.testing.checkpoints import fit_one_step, tiny_net

    out = tmp_path_factory.mktemp("ckpt_prep")
    conf = out / "prep.yaml"
    conf.write_text(yaml.safe_dump({**TRAINED, "cache_dir": str(out / "cache"), "workers": 1}))
    dm = VINetDataModule(
        str(synth_dataset),
        prep_config=str(conf),
        block_s=4.0,
        guard_s=2.0,
        batch_size=8,
        num_workers=0,
    )
    torch.manual_seed(0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # Lightning's few-workers / small-dataset notes
        trainer = fit_one_step(VINetModule(net=tiny_net(5, window=40)), dm, out)
    path = out / "trained.ckpt"
    trainer.save_checkpoint(path)
    return path, dm


@pytest.fixture(scope="module")
def loaded(trained):
    """load_vinet_checkpoint of the trained checkpoint, once (rebuilding the net takes ~1 s)."""
    from vinet_lightning.nav.vinet_predictor import load_vinet_checkpoint

    return load_vinet_checkpoint(trained[0])


def test_checkpoint_carries_resolved_preprocessing(trained):
    path, dm = trained
    raw = torch.load(path, map_location="cpu", weights_only=False)
    state = raw["VINetDataModule"]
    assert state["prep"] == dm.prep.resolved()
    assert state["prep"]["code"] == code_digest()
    assert state["prep_fingerprint"] == dm.prep.fingerprint()
    assert state["prep"]["patch"]["side_m"] == 0.45 and state["prep"]["window"] == 40
    # the topic map's content travels, not its name: rebuilt without conf/data/topics
    assert state["prep"]["topics"]["imu"] == "/imu/data"
    back = prep_config_from_resolved(state["prep"])
    assert back.fingerprint() == dm.prep.fingerprint()  # the very cache entries it trained on
    assert back.patch == dm.prep.patch and back.window == 40 and back.imu_rate_hz == 25.0
    # the checkpoint reloads through Lightning's weights-only loader (plain data only)
    torch.load(path, map_location="cpu", weights_only=True)


def test_predictor_uses_the_checkpoint_preprocessing(trained, loaded):
    from vinet_lightning.nav.vinet_predictor import VINetPredictor

    path, dm = trained
    assert loaded[5] == dm.prep.resolved()
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no "no preprocessing settings" fallback warning
        pred = VINetPredictor(path, list(KNOWN_TERRAINS))
    assert pred.prep_source == "checkpoint"
    # everything that shapes a run-time sample is the training's (pairing: same_time at run time)
    assert settings_diff(pred.prep.resolved(), dm.prep.resolved()) == []
    assert pred.prep.fingerprint() == dm.prep.fingerprint()
    assert pred.summary()["trained_pairing"] == "nearest"
    # a --prep that agrees except for pairing / labels / cache location is accepted
    same = dm.prep.replace(pairing={"mode": "same_time"}, cache_dir="elsewhere", workers=3)
    pred = VINetPredictor(path, list(KNOWN_TERRAINS), same, checkpoint=loaded)
    assert pred.prep_source == "checkpoint" and pred.prep.cache_dir != "elsewhere"


def test_contradicting_prep_is_one_clear_error(trained, loaded):
    from vinet_lightning.nav.vinet_predictor import VINetPredictor

    path, dm = trained
    with pytest.raises(UserError) as e:  # the defaults
        VINetPredictor(path, list(KNOWN_TERRAINS), load_prep_config(), checkpoint=loaded)
    msg = str(e.value)
    assert str(path) in msg and "leave --prep out" in msg
    assert "patch.side_m: trained 0.45, --prep 0.5" in msg and "imu_rate_hz" in msg
    with pytest.raises(UserError, match=r"cutoff_ratio: trained 0.7, --prep 0.8"):
        VINetPredictor(
            path, list(KNOWN_TERRAINS), dm.prep.replace(cutoff_ratio=0.8), checkpoint=loaded
        )


def test_old_checkpoint_falls_back_with_a_warning(trained, loaded, tmp_path):
    from vinet_lightning.nav.vinet_predictor import VINetPredictor

    path, dm = trained
    raw = torch.load(path, map_location="cpu", weights_only=False)
    for k in ("prep", "prep_fingerprint"):
        del raw["VINetDataModule"][k]
    old = tmp_path / "old.ckpt"
    torch.save(raw, old)
    with pytest.warns(UserWarning, match="no preprocessing settings in it.*using --prep"):
        pred = VINetPredictor(old, list(KNOWN_TERRAINS), dm.prep)
    assert pred.prep is dm.prep and pred.prep_source == "--prep" and pred.trained_prep is None
    as_old = (*loaded[:5], None)  # what load_vinet_checkpoint gave for `old`
    # without --prep: conf/data/default.yaml, whose window (60) is not this net's (40)
    with pytest.warns(UserWarning, match="using conf/data/default.yaml"):
        with pytest.raises(UserError, match="network window 40"):
            VINetPredictor(old, list(KNOWN_TERRAINS), checkpoint=as_old)
    # samples made by other preprocessing code: a warning, the settings still used
    newer = (*loaded[:5], {**loaded[5], "code": "0123456789abcdef"})
    with pytest.warns(UserWarning, match="other preprocessing code .digest 0123456789abcdef"):
        pred = VINetPredictor(path, list(KNOWN_TERRAINS), checkpoint=newer)
    assert pred.prep_source == "checkpoint" and pred.prep.patch.side_m == 0.45
    # settings this code does not know (a checkpoint of a later version): one UserError
    alien = (*loaded[:5], {**loaded[5], "imu_magic": 1})
    with pytest.raises(UserError, match=r"VINetDataModule prep: unknown field\(s\) imu_magic"):
        VINetPredictor(path, list(KNOWN_TERRAINS), checkpoint=alien)


def test_restored_state_of_other_preprocessing_names_the_difference(
    trained, synth_dataset, synth_cache
):
    """fit/test with a checkpoint of another preprocessing config: the split is recomputed and
    the warning says which settings differ."""
    _, dm = trained
    other = VINetDataModule(
        str(synth_dataset), cache_dir=synth_cache, block_s=4.0, guard_s=2.0, num_workers=0
    )
    other.load_state_dict(dm.state_dict())
    with pytest.warns(UserWarning, match=r"preprocessing differs: .*patch\.side_m.*window"):
        other.setup("fit")
    assert other.imu_mean == dm.imu_mean  # the checkpoint's normalisation still applies
