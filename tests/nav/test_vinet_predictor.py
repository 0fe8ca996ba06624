"""VINet in the loop: a tiny real checkpoint drives the scheduler from live camera + IMU, and the
samples it classifies equal what the data pipeline builds from the recorded log."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
import torch

from vinet_lightning.errors import UserError

torch.set_num_threads(2)

CLASSES = ["black_carpet", "mulch"]  # the two controllers of tests/nav/conftest.py
MEAN = [0.01, -0.002, 9.8, 0.0, 0.0, 0.01, 0.5, 0.52]
STD = [0.3, 0.2, 0.08, 0.05, 0.05, 0.12, 0.15, 0.16]


@pytest.fixture(scope="module")
def ckpt(tmp_path_factory):
    """A tiny VINet (mobilenetv3_small_050, random init) fitted 1 step by a Lightning Trainer on
    the synthetic datamodule at the real input sizes, saved with the known class names,
    non-trivial normalisation statistics and, as VINetDataModule saves them, the resolved
    default preprocessing settings (tests/data/test_checkpoint_prep.py trains through the real
    VINetDataModule)."""
    from vinet_lightning.lit.module import VINetModule
    from vinet_lightning.testing.checkpoints import fit_one_step, tiny_net
    from vinet_lightning.testing.synthetic_data import SyntheticDataModule

    out = tmp_path_factory.mktemp("ckpt")
    net = tiny_net(num_classes=2, window=60)
    model = VINetModule(net=net)
    dm = SyntheticDataModule(
        num_classes=2,
        patch_size=128,
        n_train=8,
        n_val=4,
        n_test=4,
        unknown_terrains=0,
        batch_size=4,
    )
    trainer = fit_one_step(model, dm, out)
    model.class_names = list(CLASSES)
    dm.imu_mean, dm.imu_std = list(MEAN), list(STD)
    path = out / "tiny.ckpt"
    trainer.save_checkpoint(path)
    from vinet_lightning.preprocess.settings import load_prep_config

    raw = torch.load(path, map_location="cpu", weights_only=True)
    raw["SyntheticDataModule"]["prep"] = load_prep_config().resolved()
    raw["vinet"].pop("spec")  # the one fit wrote was of synthetic data: derived from `prep` now
    torch.save(raw, path)
    return path


def _straight(length=2.4):
    from vinet_lightning.control.reference import ReferenceSpec, make_reference

    # from concrete (x = -1) onto grass (x >= 0, world `transition`): a terrain change in view
    spec = ReferenceSpec(shape="straight", speed=0.3, length=length)
    return make_reference(spec, "straight").transformed(-1.0, 0.0, 0.0)


def _truncate(src, dst, until_ns):
    """Copy an MCAP log with only the messages logged up to ``until_ns`` (and its metadata)."""
    from mcap.reader import make_reader
    from mcap.writer import Writer

    with open(src, "rb") as fi, open(dst, "wb") as fo:
        r = make_reader(fi)
        w = Writer(fo)
        w.start(profile="ros2", library="test")
        schemas, chans = {}, {}
        for md in r.iter_metadata():
            w.add_metadata(md.name, md.metadata)
        for sc, ch, msg in r.iter_messages(log_time_order=True):
            if msg.log_time > until_ns:
                continue
            if sc.id not in schemas:
                schemas[sc.id] = w.register_schema(sc.name, sc.encoding, sc.data)
            if ch.id not in chans:
                chans[ch.id] = w.register_channel(
                    ch.topic, ch.message_encoding, schemas[sc.id], ch.metadata
                )
            w.add_message(chans[ch.id], msg.log_time, msg.data, msg.publish_time, msg.sequence)
        w.finish()


def test_bad_checkpoints(tmp_path, ckpt, controllers):
    from vinet_lightning.nav.vinet_predictor import VINetPredictor

    with pytest.raises(UserError, match="no such checkpoint"):
        VINetPredictor(tmp_path / "missing.ckpt", list(controllers))
    junk = tmp_path / "junk.ckpt"
    junk.write_bytes(b"not a checkpoint at all")
    with pytest.raises(UserError, match="not a readable PyTorch checkpoint"):
        VINetPredictor(junk, list(controllers))
    raw = torch.load(ckpt, map_location="cpu", weights_only=False)
    foreign = tmp_path / "foreign.ckpt"
    torch.save({k: v for k, v in raw.items() if k != "vinet"}, foreign)
    with pytest.raises(UserError, match="not a VINet checkpoint"):
        VINetPredictor(foreign, list(controllers))
    no_norm = tmp_path / "no_norm.ckpt"
    torch.save({k: v for k, v in raw.items() if k != "SyntheticDataModule"}, no_norm)
    with pytest.raises(UserError, match="no IMU normalisation"):
        VINetPredictor(no_norm, list(controllers))
    with pytest.raises(UserError, match="mulch, which has no controller"):
        VINetPredictor(ckpt, ["black_carpet"])


def test_loop_inputs_equal_the_data_pipeline(tmp_path, ckpt, controllers):
    """Record a run driven by VINet; each classified sample equals process_log's same_time
    sample of the log cut where the predictor's streams ended, and the full log's too (patch and,
    with the causal IMU filter, the IMU window bit for bit)."""
    from vinet_lightning.control.scheduler import Scheduler, SchedulerSettings
    from vinet_lightning.nav.driver import TrackingDriver
    from vinet_lightning.nav.vinet_predictor import VINetPredictor
    from vinet_lightning.preprocess.samples import process_log
    from vinet_lightning.preprocess.settings import load_prep_config
    from vinet_lightning.sim.recorder import record
    from vinet_lightning.sim.sensors import START_NS

    ref = _straight()
    pred = VINetPredictor(ckpt, list(controllers), keep_inputs=True)
    sched = Scheduler(list(controllers), SchedulerSettings.no_debounce("black_carpet", 1.0))
    drv = TrackingDriver(controllers, ref, scheduler=sched, predictor=pred)
    log = tmp_path / "vinet_run.mcap"
    record("transition", log, duration_s=6.0, seed=4, driver=drv, start_pose=ref.start_pose())
    recs = pred.records
    # a prediction for every frame once moving (5 Hz camera), one control tick after the frame
    assert len(recs) >= 20, (len(recs), dict(pred.skipped))
    assert set(pred.skipped) <= {"standing_still", "imu_window_past_log_edge"}  # first 2 s
    t_frames = np.array([r["t_frame"] for r in recs]) - START_NS * 1e-9
    assert np.allclose(np.diff(t_frames), 0.2, atol=1e-6)
    assert all(abs(r["t"] - (tf + 0.05)) < 1e-6 for r, tf in zip(recs, t_frames))
    # the raw inputs (uint8 patch, IMU window in physical units) through the one inference path
    # give the eager network's probabilities on CachedBatches' normalisation of the same sample
    net = pred.module.net.eval()
    for r in recs:
        assert r["patch"].shape == (3, 128, 128) and r["patch"].dtype == np.uint8
        assert r["imu_raw"].shape == (60, 8) and r["imu_raw"].dtype == np.float32
        imu = (r["imu_raw"] - np.float32(MEAN)) * (1 / np.float32(STD))
        with torch.inference_mode():
            ref = torch.softmax(
                net(
                    torch.from_numpy(r["patch"][None] / np.float32(255.0)),
                    torch.from_numpy(imu[None]),
                ),
                dim=1,
            )[0].numpy()
        assert np.allclose(r["probs"], ref, atol=1e-5)
    assert abs(np.mean([((r["imu_raw"][:, 2] - MEAN[2]) / STD[2]).mean() for r in recs])) < 3
    # the predictions drive the scheduler (no debounce: every known prediction switches)
    lg = drv.log
    by_t = {round(r["t"], 6): r["class"] for r in recs}
    got = {round(t, 6): p for t, p in zip(lg.t, lg.prediction) if p is not None}
    assert got == by_t
    for p, a in zip(lg.prediction, lg.active):
        if p is not None:
            assert a == p

    cfg = load_prep_config()
    cfg = dataclasses.replace(
        cfg,
        pairing=dataclasses.replace(cfg.pairing, mode="same_time"),
        labels=dataclasses.replace(cfg.labels, drop_mixed=False),
    )
    full = process_log(log, cfg)
    row_of = {round(float(t), 6): i for i, t in enumerate(full.index["t"])}
    diffs = []
    for r in recs:
        i = row_of[round(r["t_frame"], 6)]
        assert np.array_equal(full.images[full.index["img"][i]], r["patch"])
        diffs.append(np.abs(full.imu[i] - r["imu_raw"]) / np.float32(STD))
    d = np.stack(diffs)  # (predictions, D, 8) in units of the channel's std
    # the causal IMU filter (imu_filter: causal, the default) never sees what comes after the
    # frame: the run-time window equals the full log's bit for bit (zero_phase: it differed)
    assert d.max() == 0.0, d.max()
    # exact: the log cut where the predictor's streams ended gives the very same sample
    for r in recs[:: max(1, len(recs) // 3)]:
        cut = tmp_path / "cut.mcap"
        _truncate(log, cut, START_NS + round(r["until_s"] * 1e9))
        part = process_log(cut, cfg)
        j = {round(float(t), 6): k for k, t in enumerate(part.index["t"])}[round(r["t_frame"], 6)]
        assert np.array_equal(part.images[part.index["img"][j]], r["patch"])
        assert np.array_equal(part.imu[j], r["imu_raw"])


def test_navigate_with_ckpt(tmp_path, ckpt, bundles, capsys):
    """`navigate --ckpt` adds the VINet row to the tracking table and its JSON runs."""
    from vinet_lightning.nav.__main__ import main

    course = tmp_path / "short.yaml"
    course.write_text(
        "world: transition\nstart: [-0.6, 0.0, 0.0]\n"
        "references:\n  straight: {shape: straight, speed: 0.3, length: 1.8}\n"
        "seeds: [0]\nbaselines: [mulch]\nlabels: paper\nsettle_s: 0.5\n"
    )
    rc = main(
        [
            "navigate",
            "--course",
            str(course),
            "--controllers",
            str(bundles),
            "--ckpt",
            str(ckpt),
            "--out-dir",
            str(tmp_path / "nav"),
            "--quiet",
        ]
    )
    assert rc == 0
    out = capsys.readouterr().out
    assert "adaptive (VINet)" in out and "predictions" in out
    runs = json.loads((tmp_path / "nav" / "short.json").read_text())["runs"]
    v = [r for r in runs if r["mode"] == "adaptive (VINet)"]
    assert len(v) == 1 and v[0]["classifier"]["predictions"] >= 10
    assert set(v[0]["classifier"]["classes"]) <= set(CLASSES)
    assert v[0]["classifier"]["prep"] == "checkpoint"  # no --prep: the checkpoint's settings
    with pytest.raises(SystemExit) as e:
        main(
            [
                "navigate",
                "--course",
                str(course),
                "--controllers",
                str(bundles),
                "--ckpt",
                str(tmp_path / "nope.ckpt"),
                "--out-dir",
                str(tmp_path / "nav2"),
            ]
        )
    assert e.value.code == 2
    assert "no such checkpoint" in capsys.readouterr().err


def test_navigate_refuses_a_crafted_checkpoint(tmp_path, bundles, capsys):
    """Issue 19.2: `nav navigate --ckpt evil.ckpt` (a pickle payload that would write a marker)
    is one clear error; the payload never runs and nothing is written."""
    import builtins

    from vinet_lightning.nav.__main__ import main

    marker = tmp_path / "marker"

    class Payload:
        def __reduce__(self):
            return (builtins.exec, (f"open({str(marker)!r}, 'w').write('ran')",))

    evil = tmp_path / "evil.ckpt"
    torch.save({"state_dict": {}, "vinet": {"net": {}}, "x": Payload()}, evil)
    out = tmp_path / "nav"
    with pytest.raises(SystemExit) as info:
        main(
            [
                "navigate",
                "--ckpt",
                str(evil),
                "--controllers",
                str(bundles),
                "--out-dir",
                str(out),
                "--quiet",
            ]
        )
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert (
        "error: --ckpt" in err and "refused: it holds the pickled global" in err and "exec`" in err
    )
    assert not marker.exists() and not out.exists()
