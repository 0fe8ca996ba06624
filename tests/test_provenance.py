"""Provenance of result files: real git, real files, the refusal of a row with mixed settings."""

from __future__ import annotations

import argparse
import json
import subprocess
from pathlib import Path

import pytest

import vinet_lightning.provenance as provenance_module
from vinet_lightning.errors import UserError
from vinet_lightning.provenance import (
    data_fingerprint,
    git_state,
    provenance,
    require_same_settings,
    write_result,
)


def test_write_result_records_commit_args_seed_data(tmp_path: Path) -> None:
    data = tmp_path / "logs"
    data.mkdir()
    (data / "a.mcap").write_bytes(b"x" * 10)
    args = argparse.Namespace(out=tmp_path / "r.json", epochs=3, logs=[data])
    path = write_result(args.out, {"acc": 0.9}, args=args, seed=7, data=data)
    body = json.loads(path.read_text())
    assert body["acc"] == 0.9
    p = body["provenance"]
    head = subprocess.run(
        ["git", "rev-parse", "HEAD"], capture_output=True, text=True, cwd=Path(__file__).parent
    ).stdout.strip()
    # the commit of the process's start; when HEAD moved since (a commit landed during the test
    # run, as on a shared tree), the state at writing is beside it
    assert p["commit"] == provenance_module._STARTED["commit"] and len(p["commit"]) == 40
    assert isinstance(p["dirty"], bool)
    if p["commit"] != head:
        assert p["at_write"]["commit"] == head
    assert p["seed"] == 7 and p["args"]["epochs"] == 3 and p["args"]["out"] == str(args.out)
    assert p["data"]["files"] == 1 and len(p["data"]["names_sizes_blake2b"]) == 32
    assert p["cores"] >= 1 and len(p["loadavg"]) == 3
    assert "numpy" in p["packages"] and p["time_utc"].endswith("+00:00")
    # the folder's fingerprint changes with any resized or added file
    before = p["data"]["names_sizes_blake2b"]
    (data / "b.mcap").write_bytes(b"y")
    assert data_fingerprint(data)["names_sizes_blake2b"] != before


def test_git_absent_is_said(tmp_path: Path) -> None:
    st = git_state(tmp_path)
    assert st["commit"] is None and st["dirty"] is None and "not a git repository" in st["git"]


def test_data_fingerprint_of_a_cache_like_object_and_a_string() -> None:
    class Cache:
        fingerprint = "abc123"
        root = Path("/tmp/cache")

    assert data_fingerprint(Cache())["fingerprint"] == "abc123"
    assert data_fingerprint("deadbeef") == {"fingerprint": "deadbeef", "method": "given"}
    assert provenance()["data"] is None


def test_require_same_settings_names_row_and_setting() -> None:
    same = {"fold0": {"epochs": 8, "seed": 0}, "fold1": {"epochs": 8, "seed": 1}}
    require_same_settings("imu+img", same, ignore=["seed"])
    odd = {"fold0": {"train": {"epochs": 8}}, "fold1": {"train": {"epochs": 12}}}
    with pytest.raises(UserError, match=r"row 'imu\+img'.*'train.epochs'.*fold1: 12"):
        require_same_settings("imu+img", odd)
    with pytest.raises(UserError, match="absent"):
        require_same_settings("r", {"a": {"maps": 16}, "b": {}})
