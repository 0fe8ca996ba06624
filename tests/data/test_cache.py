"""The sample cache: fast reruns, rebuilding only what changed, and crash safety."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from vinet_lightning.data.cache import build_cache
from vinet_lightning.testing.synthetic_logs import SynthLog, write_synthetic_log


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    d = tmp_path_factory.mktemp("tiny")
    for k, name in enumerate(("concrete", "grass", "mulch")):
        write_synthetic_log(
            d / f"{name}.mcap",
            SynthLog(
                duration_s=5.0,
                stripes=[(-1e9, name)],
                camera_hz=5.0,
                width=96,
                height=72,
                fx=66.0,
                seed=k,
            ),
        )
    return d


@pytest.fixture()
def logs(tmp_path, tiny):
    d = tmp_path / "logs"
    shutil.copytree(tiny, d)
    return d


def _arrays(cs):
    return {e.log.name: [np.asarray(a) for a in e.arrays()] for e in cs.entries}


def test_rerun_with_nothing_changed_is_fast_and_builds_nothing(logs, prep):
    first = build_cache(logs, prep, progress=False)
    assert first.built == 3 and len(first.entries) == 3
    t = time.perf_counter()
    again = build_cache(logs, prep, progress=False)
    dt = time.perf_counter() - t
    assert again.built == 0 and again.fingerprint == first.fingerprint
    assert dt < 1.0, f"unchanged rerun took {dt:.2f} s"
    # a touched but unchanged file is re-hashed, not rebuilt
    os.utime(logs / "grass.mcap", None)
    assert build_cache(logs, prep, progress=False).built == 0


def test_changed_log_rebuilds_only_that_log(logs, prep):
    first = build_cache(logs, prep, progress=False)
    before = {e.log.name: e.dir for e in first.entries}
    write_synthetic_log(
        logs / "grass.mcap",
        SynthLog(duration_s=5.0, stripes=[(-1e9, "grass")], seed=9, width=96, height=72, fx=66.0),
    )
    second = build_cache(logs, prep, progress=False)
    after = {e.log.name: e.dir for e in second.entries}
    assert second.built == 1
    assert after["grass.mcap"] != before["grass.mcap"]
    assert all(after[k] == before[k] for k in ("concrete.mcap", "mulch.mcap"))
    assert second.fingerprint != first.fingerprint


def test_changed_config_builds_its_own_entries_and_keeps_the_old(logs, prep):
    a = build_cache(logs, prep, progress=False)
    other = prep.replace(patch={"side_m": 0.4})
    b = build_cache(logs, other, progress=False)
    assert b.built == 3 and b.root != a.root
    assert build_cache(logs, prep, progress=False).built == 0  # switching back costs nothing
    # options that do not change samples do not change the fingerprint
    assert prep.replace(workers=4, cache_dir="/elsewhere").fingerprint() == prep.fingerprint()


def test_parallel_workers_give_the_same_samples(logs, prep):
    first = build_cache(logs, prep, progress=False)
    seq = _arrays(first)
    # a fresh cache folder: the logs are hashed in the workers, then built
    par_cfg = prep.replace(cache_dir=prep.cache_dir + "_par")
    par_set = build_cache(logs, par_cfg, workers=2, progress=False)
    par = _arrays(par_set)
    assert par_set.built == 3 and par_set.fingerprint == first.fingerprint
    assert [e.digest for e in par_set.entries] == [e.digest for e in first.entries]
    memo = json.loads((Path(par_cfg.cache_dir) / "hashes.json").read_text())
    assert memo == json.loads((Path(prep.cache_dir) / "hashes.json").read_text())
    assert build_cache(logs, par_cfg, workers=2, progress=False).built == 0  # memo hits only
    # a memo lost with the entries kept: rehashed in the workers, nothing rebuilt
    (Path(par_cfg.cache_dir) / "hashes.json").unlink()
    again = build_cache(logs, par_cfg, workers=2, progress=False)
    assert again.built == 0 and len(again.entries) == 3
    assert seq.keys() == par.keys()
    for k in seq:
        for x, y in zip(seq[k], par[k]):
            assert np.array_equal(x, y)


CRASH = """
import os, signal, sys
import numpy as np
from vinet_lightning.data.cache import build_cache
from vinet_lightning.preprocess.settings import load_prep_config
real, n = np.save, [0]
def save(path, arr, *a, **k):
    real(path, arr, *a, **k)
    n[0] += 1
    if n[0] == 2:  # images.npy and imu.npy written, index and meta not yet: power cut
        os.kill(os.getpid(), signal.SIGKILL)
np.save = save
build_cache(sys.argv[1], load_prep_config(cache_dir=sys.argv[2], workers=1), progress=False)
"""


def test_crash_mid_prepare_leaves_nothing_a_rerun_trusts(logs, prep, tmp_path):
    one = tmp_path / "one"
    one.mkdir()
    shutil.copy2(logs / "mulch.mcap", one / "mulch.mcap")
    r = subprocess.run([sys.executable, "-c", CRASH, str(one), prep.cache_dir], capture_output=True)
    assert r.returncode == -9, r.stderr.decode()[-2000:]
    root = next(p for p in (tmp_path / "cache").iterdir() if p.is_dir())
    leftovers = [p.name for p in root.iterdir() if p.name.startswith(".")]
    assert leftovers and not any((p / "meta.json").exists() for p in root.iterdir() if p.is_dir())
    cs = build_cache(one, prep, progress=False)
    assert cs.built == 1 and len(cs.entries) == 1
    assert not [p for p in root.iterdir() if p.name.startswith(".")]  # stale temp removed
    images, imu, index = cs.entries[0].arrays()
    meta = json.loads((cs.entries[0].dir / "meta.json").read_text())
    assert len(index) == len(imu) == meta["samples"] > 0 and len(images) == len(index)


def test_bad_log_is_named_and_others_are_kept(logs, prep, tmp_path):
    (logs / "broken.mcap").write_bytes(b"\x89MCAP0\r\n" + b"\x00" * 50)
    with pytest.raises(Exception, match=r"broken\.mcap.*--skip-bad"):
        build_cache(logs, prep, progress=False)
    cs = build_cache(logs, prep, progress=False, skip_bad=True)
    assert sorted(e.log.name for e in cs.entries) == ["concrete.mcap", "grass.mcap", "mulch.mcap"]


@pytest.mark.parametrize("damage", ["short_images", "empty_meta", "missing_imu"])
def test_entry_damaged_after_the_rename_is_rebuilt(logs, prep, damage):
    """Entries are not fsync'd: what a power loss can leave (an array file short or empty, an
    empty meta.json, a file gone) fails the size check and is rebuilt, the rest is kept."""
    first = build_cache(logs, prep, progress=False)
    good = {e.log.name: [np.asarray(a).copy() for a in e.arrays()] for e in first.entries}
    d = next(e.dir for e in first.entries if e.log.name == "grass.mcap")
    meta = json.loads((d / "meta.json").read_text())
    assert set(meta["bytes"]) == {"images", "imu", "index"}
    assert meta["bytes"]["images"] == (d / "images.npy").stat().st_size
    if damage == "short_images":
        with open(d / "images.npy", "r+b") as fh:
            fh.truncate(meta["bytes"]["images"] // 2)
    elif damage == "empty_meta":
        (d / "meta.json").write_text("")
    else:
        (d / "imu.npy").unlink()
    again = build_cache(logs, prep, progress=False)
    assert again.built == 1 and len(again.entries) == 3
    assert again.fingerprint == first.fingerprint
    for name, arrays in _arrays(again).items():
        assert all(np.array_equal(a, b) for a, b in zip(arrays, good[name])), name


def test_entry_of_older_code_without_sizes_is_trusted(logs, prep):
    """An entry written (and fsync'd) before sizes were recorded is not rebuilt."""
    first = build_cache(logs, prep, progress=False)
    d = first.entries[0].dir
    meta = json.loads((d / "meta.json").read_text())
    del meta["bytes"]
    (d / "meta.json").write_text(json.dumps(meta))
    assert build_cache(logs, prep, progress=False).built == 0
    (d / "index.npy").unlink()  # but a file gone is still noticed
    assert build_cache(logs, prep, progress=False).built == 1


@pytest.fixture(scope="module")
def damaged(tmp_path_factory):
    """A clean 6 s log and a copy with one bit flipped in two of its chunks (two losses)."""
    from mcap_damage import chunk_flips, make_original

    d = tmp_path_factory.mktemp("damaged")
    o = make_original(d / "clean.mcap")
    a, b = chunk_flips(o)[1], chunk_flips(o)[3]
    data = bytearray(a.data)
    for off in b.spots:  # both flips in one file
        data[off] = b.data[off]
    (d / "broken.mcap").write_bytes(bytes(data))
    return d


def test_damage_of_entries_built_now_is_reported_with_the_full_list(damaged, prep, capsys, quiet):
    from vinet_lightning.data import VINetDataModule
    from vinet_lightning.data.__main__ import main

    # prepare: the count, the first losses, and where the full list is
    assert main(["prepare", str(damaged), "--cache-dir", prep.cache_dir, "--workers", "1"]) == 0
    err = capsys.readouterr().err
    assert "1 of the 2 cache entries built now come from damaged" in err
    assert "broken.mcap" in err and "clean.mcap" not in err
    listed = Path(err.split("full list: ")[1].split()[0])
    full = json.loads(listed.read_text())
    assert (
        list(full) == [str(damaged / "broken.mcap")]
        and len(full[str(damaged / "broken.mcap")]) >= 2
    )
    # nothing built now: nothing repeated
    build_cache(damaged, prep, progress=False)
    assert "damaged" not in capsys.readouterr().err
    # fit / test build through the datamodule's prepare_data: the same report
    fresh = str(Path(prep.cache_dir).parent / "cache2")
    dm = VINetDataModule(
        sources=str(damaged), cache_dir=fresh, split="all_known", num_workers=0, prepare_workers=1
    )
    dm.prepare_data()
    err = capsys.readouterr().err
    assert "1 of the 2 cache entries built now" in err and "warnings.json" in err
