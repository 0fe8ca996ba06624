"""The fold records the BorealTC report (sweep/analysis/borealtc.py) reads: outer (nested)
results and the inner-fold results that make their choices (tests/sweep)."""

from __future__ import annotations

import json
from pathlib import Path

CANDS = {"f16e8": {"filters": 16, "epochs": 8}, "f32e12": {"filters": 32, "epochs": 12}}
ROW = "protocol/protocol/spectral/10/nested"


def outer(fold: int, seed: int, chosen: str = "f16e8", data: str = "abc", **changes) -> dict:
    """A nested row's member: fold ``fold``, seed ``seed``, run with candidate ``chosen`` on data
    of fingerprint ``data``; ``changes`` replace fields."""
    r = {
        "protocol": "protocol",
        "setting": "protocol",
        "model": "spectral",
        "channels": 10,
        "fold": fold,
        "seed": seed,
        "tag": "nested",
        "kind": "outer",
        "class_names": ["A", "B"],
        "confusion": [[3, 1], [0, 4]],
        "acc": 0.875,
        "test_windows": 8,
        "train_windows": 20,
        "val_windows": 2,
        "best_epoch": 0,
        "val_acc": 0.5,
        "lr": 1e-3,
        "wall_s": 1.0,
        "chosen": chosen,
        "candidates": CANDS,
        "inner_folds": 2,
        **CANDS[chosen],
        "provenance": {"commit": "c" * 40, "data": {"fingerprint": data}},
    }
    r.update(changes)
    return r


def inner(outer_fold: int, j: int, candidate: str, acc: float) -> dict:
    """The result of ``candidate`` on inner fold ``j`` of outer fold ``outer_fold``."""
    return {
        "protocol": "protocol",
        "setting": "protocol",
        "model": "spectral",
        "channels": 10,
        "kind": "inner",
        "outer_fold": outer_fold,
        "fold": j,
        "candidate": candidate,
        "acc": acc,
        "tag": f"inner_{candidate}",
    }


def inner_choosing(fold: int, best: str) -> list[dict]:
    """Both inner folds of outer fold ``fold`` for every candidate, ``best`` scoring highest."""
    return [inner(fold, j, c, 0.9 if c == best else 0.8) for c in CANDS for j in range(2)]


def write_runs(out: Path, records: list[dict]) -> Path:
    """``records`` as the fold files of ``out/runs`` (replacing any there); returns that folder."""
    runs = out / "runs"
    runs.mkdir(exist_ok=True)
    for f in runs.glob("*.json"):
        f.unlink()
    for i, r in enumerate(records):
        (runs / f"r{i:02d}.json").write_text(json.dumps(r))
    return runs
