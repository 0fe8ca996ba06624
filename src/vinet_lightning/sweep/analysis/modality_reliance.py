"""How much a trained VINet relies on each modality: its test accuracy with one branch silenced.

For each checkpoint (a sweep trial's ``checkpoints/best.ckpt``, or any ``fit``'s), the test split
of the experiment is run three times through the module's own test loop: as trained, with F_img
zeroed before the fusion (the head sees only the IMU branch), and with F_imu zeroed (only the
image branch). A model whose accuracy does not move when the IMU is silenced ignores the IMU.
Also printed: the learned fusion weights' mean per branch (``LearnedWeightFusion``).

    python -m vinet_lightning.sweep.analysis modality-reliance \\
        runs/sweeps/cls5_comparison-cpu_smoke/trial_00*/ [--sources out/sim_default] \\
        [--metric test/acc_unknown]

Writes bench/results/modality_reliance.json (one row per checkpoint).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
from pathlib import Path

from vinet_lightning.errors import UserError
from vinet_lightning.provenance import write_result

__all__ = ["add_arguments", "reliance", "run"]

#: relative to the working directory (the repository root), as every other result path
RESULTS = Path("bench") / "results" / "modality_reliance.json"


def _checkpoint(path: Path) -> Path:
    return path / "checkpoints" / "best.ckpt" if path.is_dir() else path


def _job_pairs(job: Path) -> list[tuple[str, str]] | None:
    """The (flag, value) pairs of a trial's job.json command line, or None without the file."""
    if not job.is_file():
        return None
    args = json.loads(job.read_text())["args"]
    return list(zip(args[::2], args[1::2]))


def _label(path: Path) -> str:
    pairs = _job_pairs(path / "job.json") if path.is_dir() else None
    if pairs is not None:
        keep = [
            v if k == "--config" else f"{k[2:]}={v}"
            for k, v in pairs
            if not k.startswith("--trainer")
        ]
        return " ".join(keep).replace("conf/", "")
    return str(path)


def _sources(path: Path, override: str | None) -> str:
    """``--sources``, else the trial's own (its job.json's ``--data.init_args.sources``), else
    the simulated default set."""
    if override:
        return override
    job = path / "job.json" if path.is_dir() else path.parent.parent / "job.json"
    sources = next((v for k, v in _job_pairs(job) or [] if k == "--data.init_args.sources"), None)
    return sources or str(Path("out") / "sim_default")


def reliance(ckpt: Path, sources: str, metric: str) -> dict:
    import lightning.pytorch as pl  # after parsing: --help needs no Lightning
    import torch

    from vinet_lightning.artifacts.checkpoint_dict import datamodule_state, read_checkpoint_dict
    from vinet_lightning.data import VINetDataModule
    from vinet_lightning.lit.checkpoint import load_vinet_checkpoint

    module = load_vinet_checkpoint(ckpt)[0]  # weights only: no code in the file runs
    state = datamodule_state(read_checkpoint_dict(ckpt, "checkpoint"))
    if state is None or not isinstance(state.get("split_spec"), dict):
        raise UserError(
            f"checkpoint {ckpt}: no datamodule split settings (VINetDataModule split_spec); "
            "use a checkpoint of `python -m vinet_lightning fit` with VINetDataModule"
        )
    split = state["split_spec"]
    dm = VINetDataModule(
        sources=sources,
        terrains=state.get("catalog") or "paper",  # the checkpoint's own catalog
        split=split["name"],
        label_table=state["label_table"],
        imu_channels=state["imu_channels"],
        modality="both",
        batch_size=128,
        num_workers=0,
        val_fraction=split["val_fraction"],
        block_s=split["block_s"],
        guard_s=split["guard_s"],
        seed=split["seed"],
    )
    fusion = module.net.fusion
    if fusion is None:
        raise UserError(f"{ckpt}: not a two-branch VINet (modality {module.net_config.modality})")
    silence: dict[str, str | None] = {"mode": None}

    def hook(_m, args):
        f_img, f_imu = args
        if silence["mode"] == "image":
            f_img = torch.zeros_like(f_img)
        elif silence["mode"] == "imu":
            f_imu = torch.zeros_like(f_imu)
        return f_img, f_imu

    fusion.register_forward_pre_hook(hook)
    out: dict = {"checkpoint": str(ckpt)}
    for mode in (None, "image", "imu"):
        silence["mode"] = mode
        trainer = pl.Trainer(
            accelerator="cpu",
            devices=1,
            logger=False,
            enable_progress_bar=False,
            enable_model_summary=False,
            default_root_dir=str(ckpt.parent.parent),
        )
        res = trainer.test(module, datamodule=dm, verbose=False)[0]
        out[{None: "both", "image": "image_silenced", "imu": "imu_silenced"}[mode]] = float(
            res[metric]
        )
    alpha = getattr(fusion, "alpha", None)  # LearnedWeightFusion: sigma(alpha) weighs F_img
    if alpha is not None:
        out["fusion_weight_img"] = float(torch.sigmoid(alpha.detach()).mean())
    return out


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The flags of ``modality-reliance``."""
    p.add_argument("paths", nargs="+", type=Path, help="trial folders or checkpoint files")
    p.add_argument(
        "--sources",
        default=None,
        help="logs to test on (default: each trial's own sources from its job.json, else "
        "out/sim_default)",
    )
    p.add_argument("--metric", default="test/acc_unknown")
    p.add_argument("--out", type=Path, default=RESULTS)


def run(args: argparse.Namespace) -> int:
    """Test every checkpoint three times (as trained, image silenced, IMU silenced); write."""
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    rows = []
    for path in args.paths:
        sources = _sources(path, args.sources)
        row = {
            "label": _label(path),
            "sources": sources,
            **reliance(_checkpoint(path), sources, args.metric),
        }
        rows.append(row)
        print(
            f"{row['label']}\n  {args.metric}: both {row['both']:.4f}, image silenced "
            f"{row['image_silenced']:.4f}, IMU silenced {row['imu_silenced']:.4f}",
            flush=True,
        )
    by_cell: dict[str, list[dict]] = {}
    for r in rows:  # a cell: the trial's settings but its seeds (initialisation and split)
        cell = " ".join(
            w
            for w in r["label"].split()
            if not w.startswith(("seed_everything=", "data.init_args.seed="))
        )
        by_cell.setdefault(cell, []).append(r)
    summary = {}
    for cell, rs in by_cell.items():
        summary[cell] = {
            k: statistics.fmean(r[k] for r in rs)
            for k in ("both", "image_silenced", "imu_silenced")
        }
        summary[cell]["n"] = len(rs)
        print(
            f"{cell} (n={len(rs)}): both {summary[cell]['both']:.4f}, image silenced "
            f"{summary[cell]['image_silenced']:.4f}, IMU silenced "
            f"{summary[cell]['imu_silenced']:.4f}"
        )
    write_result(
        args.out,
        {"metric": args.metric, "rows": rows, "mean_by_cell": summary},
        args=args,
        data={"sources": sorted({r["sources"] for r in rows}), "checkpoints": args.paths},
    )
    print(f"wrote {args.out}")
    return 0
