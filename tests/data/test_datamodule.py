"""VINetDataModule over a real cache: the batch contract, splits, normalisation, state."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from vinet_lightning.data.datamodule import VINetDataModule
from vinet_lightning.terrains import default_catalog

KNOWN_TERRAINS = default_catalog().known  # the default catalog's lists
TERRAINS = default_catalog().classified


def _dm(synth_dataset, synth_cache, **kw):
    kw.setdefault("block_s", 4.0)
    kw.setdefault("guard_s", 2.0)
    kw.setdefault("batch_size", 16)
    kw.setdefault("num_workers", 0)
    return VINetDataModule(str(synth_dataset), cache_dir=synth_cache, **kw)


@pytest.fixture(scope="module")
def dm5(synth_dataset, synth_cache):
    dm = _dm(synth_dataset, synth_cache, split="cls5")
    dm.setup("fit")
    return dm


def test_batch_contract(dm5):
    b = next(iter(dm5.train_dataloader()))
    n = b["label"].shape[0]
    assert n == 16
    # patches travel as uint8; the network converts them on its device
    assert b["image"].dtype == torch.uint8 and b["image"].shape == (n, 3, 128, 128)
    assert int(b["image"].max()) > 1
    assert b["imu"].dtype == torch.float32 and b["imu"].shape == (n, 60, 8)
    for k in ("label", "semantic", "index"):
        assert b[k].dtype == torch.int64 and b[k].shape == (n,)
    assert dm5.class_names == list(KNOWN_TERRAINS) and dm5.num_classes == 5
    assert dm5.terrain_names[:11] == list(TERRAINS) and dm5.imu_channels == 8
    assert (
        len(dm5.imu_mean) == len(dm5.imu_std) == 8
        and dm5.fingerprint
        and dm5.label_table == "paper"
    )
    # train labels are the semantic class of a known terrain
    names = [dm5.terrain_names[i] for i in b["semantic"].tolist()]
    assert [dm5.class_names[i] for i in b["label"].tolist()] == names


def test_cls5_test_split_scored_by_navigation_label(dm5):
    assert dm5.summary()["test"].keys() == {"asphalt"}
    b = next(iter(dm5.test_dataloader()))
    # paper table: asphalt -> soil (p3)
    assert (b["label"] == KNOWN_TERRAINS.index("soil")).all()
    assert (b["semantic"] == TERRAINS.index("asphalt")).all()


def test_imu_normalisation_from_train_split_only(dm5):
    def stats(rows):
        x = []
        off = 0
        for e in dm5.entries:
            imu = np.asarray(e.arrays()[1], dtype=np.float64)
            local = rows[(rows >= off) & (rows < off + len(imu))] - off
            x.append(imu[local].reshape(-1, 8))
            off += len(imu)
        x = np.concatenate(x)
        return x.mean(0), np.maximum(x.std(0), 1e-3)

    mean, std = stats(dm5.split_rows["train"])
    assert np.allclose(dm5.imu_mean, mean, atol=1e-5) and np.allclose(dm5.imu_std, std, rtol=1e-4)
    everything = np.concatenate([dm5.split_rows[k] for k in ("train", "val", "test")])
    all_mean, _ = stats(everything)
    assert abs(all_mean[6] - mean[6]) > 0.01  # the faster test terrain would have shifted PWM
    imu = torch.cat([b["imu"] for b in dm5.train_dataloader()])
    assert imu.mean(dim=(0, 1)).abs().max() < 1e-3


def test_splits_do_not_overlap_and_are_time_blocks(dm5):
    rows = {k: set(v.tolist()) for k, v in dm5.split_rows.items()}
    assert not (rows["train"] & rows["val"]) and not (rows["train"] & rows["test"])
    t = dm5._index["t"]
    for k in ("train", "val"):
        assert len(rows[k])
    tr, va = np.sort(t[list(rows["train"])]), t[list(rows["val"])]
    # same log, same time: never closer than the guard (logs share times here, so check per terrain)
    ter = dm5._index["terrain"]
    for name in KNOWN_TERRAINS:
        a = t[[r for r in rows["train"] if ter[r] == name]]
        b = t[[r for r in rows["val"] if ter[r] == name]]
        if len(a) and len(b):
            assert np.abs(a[:, None] - b[None, :]).min() >= 2.0
    assert len(tr) and len(va)


def test_state_dict_restores_split_and_normalisation(dm5, synth_dataset, synth_cache):
    state = dm5.state_dict()
    other = _dm(
        synth_dataset, synth_cache, split="cls5", seed=7
    )  # another seed would split otherwise
    other.load_state_dict(state)
    other.setup("fit")
    assert other.imu_mean == dm5.imu_mean and other.imu_std == dm5.imu_std
    for k in ("train", "val", "test"):
        assert np.array_equal(other.split_rows[k], dm5.split_rows[k])


def test_cls11_and_six_channels(synth_dataset, synth_cache):
    dm = _dm(synth_dataset, synth_cache, split="cls11", imu_channels=6)
    dm.setup("fit")
    assert dm.num_classes == 11 and dm.class_names == list(TERRAINS)
    b = next(iter(dm.test_dataloader()))
    assert b["imu"].shape[2] == 6 and torch.equal(b["label"], b["semantic"])
    assert set(dm.summary()["test"]) == set(dm.summary()["train"])  # every terrain in both


def test_augment_only_on_train_and_two_workers(synth_dataset, synth_cache):
    dm = _dm(synth_dataset, synth_cache, split="cls5", augment=True, num_workers=2)
    dm.setup("fit")
    v1 = next(iter(dm.val_dataloader()))
    v2 = next(iter(dm.val_dataloader()))
    assert torch.equal(v1["image"], v2["image"]) and torch.equal(v1["imu"], v2["imu"])
    ds_plain = dm.dataset("train")
    ds_aug = dm.dataset("train", augment=True)
    pos = list(range(8))
    assert not torch.equal(ds_plain[pos]["image"], ds_aug[pos]["image"])
    assert torch.equal(ds_plain[pos]["label"], ds_aug[pos]["label"])
    n = sum(len(b["label"]) for b in dm.train_dataloader())
    assert n == len(dm.split_rows["train"])


def test_worker_batches_equal_in_process_batches(synth_dataset, synth_cache):
    """Workers ship the same uint8 patches and float32 IMU windows as in-process loading."""
    a = _dm(synth_dataset, synth_cache, split="cls5", num_workers=0)
    b = _dm(synth_dataset, synth_cache, split="cls5", num_workers=2)
    a.setup("fit")
    b.setup("fit")
    for x, y in zip(a.val_dataloader(), b.val_dataloader()):
        assert y["image"].dtype == torch.uint8
        for k in ("image", "imu", "label", "semantic", "index"):
            assert torch.equal(x[k], y[k]), k


def test_camera_less_log_serves_imu_only_models(synth_dataset, synth_cache, tmp_path):
    from vinet_lightning.testing.synthetic_logs import SynthLog, write_synthetic_log

    nocam = write_synthetic_log(
        tmp_path / "soil_excite.mcap",
        SynthLog(duration_s=12.0, v=0.45, camera=False, stripes=[(-1e9, "soil")], imu_hz=100.0),
        metadata={"vinet_sim": {"terrains": "soil"}},
    )
    sources = [str(synth_dataset), str(nocam)]
    imu_dm = VINetDataModule(
        sources, cache_dir=synth_cache, modality="imu", block_s=4.0, guard_s=2.0
    )
    imu_dm.setup("fit")
    both = VINetDataModule(
        sources, cache_dir=synth_cache, modality="both", block_s=4.0, guard_s=2.0
    )
    both.setup("fit")
    sizes = [int(e.meta["samples"]) for e in imu_dm.entries]
    k = next(i for i, e in enumerate(imu_dm.entries) if e.log.name == "soil_excite.mcap")
    lo, n_nocam = sum(sizes[:k]), sizes[k]
    assert n_nocam > 0 and both.skipped["no_image"] == n_nocam
    used = np.concatenate([imu_dm.split_rows[k] for k in ("train", "val")])
    assert np.any((used >= lo) & (used < lo + n_nocam))  # the camera-less samples are used
    b = next(iter(imu_dm.train_dataloader()))
    assert b["image"].shape[1:] == (3, 128, 128) and float(b["image"].abs().max()) == 0.0
