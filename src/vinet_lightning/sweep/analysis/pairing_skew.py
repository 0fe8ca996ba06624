"""What the train/robot pairing skew costs: one model's test accuracy on ``nearest`` samples (the
IMU window of when the robot is over the patch, what every shipped experiment trains with) and
on ``same_time`` samples (the window ending at the frame: all the robot can compute).

The same checkpoint is evaluated twice per stage through the training CLI (``python -m
vinet_lightning validate`` / ``test``) with only ``--data.init_args.pairing`` changed; both sample
sets come from the same logs and preprocessing otherwise (each pairing has its own cache entry;
the IMU statistics are the checkpoint's). In ``cls5`` the val split holds the known terrains
(held-out time blocks; note: ``best.ckpt`` was picked on the ``nearest`` val accuracy) and the test
split the unknown terrains, scored against their navigation labels.

    python -m vinet_lightning.sweep.analysis pairing-skew --ckpt runs/cls5/checkpoints/best.ckpt \\
        --config conf/experiment/cls5.yaml --config conf/profile/cpu_smoke.yaml [-- EXTRA CLI ARGS]

Prints a table and writes bench/results/pairing_skew.json (with provenance).
"""

from __future__ import annotations

import argparse
import os

from vinet_lightning.provenance import write_result

__all__ = ["add_arguments", "run"]

METRICS = ("test/acc", "test/balanced_acc", "test/acc_unknown", "test/acc_known")
VAL_METRICS = ("val/acc", "val/balanced_acc")
STAGES = {"validate": ("val", VAL_METRICS), "test": ("test", METRICS)}


def _evaluate(
    stage: str, ckpt: str, configs: list[str], pairing: str, extra: list[str]
) -> dict[str, float]:
    """One ``validate`` or ``test`` run of ``ckpt`` on ``pairing`` samples: its metrics and the
    number of samples of the split (``val_samples`` / ``test_samples``)."""
    from vinet_lightning.lit.cli import cli  # after parsing: --help needs no Lightning

    split, names = STAGES[stage]
    args = [stage]
    for c in configs:
        args += ["--config", c]
    args += [
        "--ckpt_path",
        ckpt,
        "--data.init_args.pairing",
        pairing,
        "--trainer.logger",
        "false",
        "--trainer.enable_progress_bar",
        "false",
        *extra,
    ]
    run = cli(args, run=True)
    metrics = {k: float(v) for k, v in run.trainer.callback_metrics.items() if k in names}
    dm = run.datamodule
    rows = dm.split_rows.get(split, ()) if hasattr(dm, "split_rows") else None
    metrics[f"{split}_samples"] = len(rows) if rows is not None else -1
    return metrics


def add_arguments(ap: argparse.ArgumentParser) -> None:
    """The flags of ``pairing-skew``."""
    ap.add_argument("--ckpt", required=True, help="a checkpoint of `python -m vinet_lightning fit`")
    ap.add_argument("--config", action="append", required=True, help="the run's config(s)")
    ap.add_argument("--out", default="bench/results/pairing_skew.json")
    ap.add_argument("--stages", nargs="+", choices=list(STAGES), default=["validate", "test"])
    ap.add_argument("extra", nargs="*", help="after --: more CLI arguments for every run")


def run(args: argparse.Namespace) -> int:
    """Validate and test the checkpoint on both pairings; print the table and write the JSON."""
    os.environ.setdefault("JSONARGPARSE_DEPRECATION_WARNINGS", "off")
    from vinet_lightning.artifacts.checkpoint_dict import (
        description_from_checkpoint,
        read_checkpoint_dict,
    )

    raw = read_checkpoint_dict(args.ckpt, "--ckpt")
    spec = description_from_checkpoint(raw, f"--ckpt {args.ckpt}")
    trained = spec.pairing if spec is not None else "unknown"
    rows: dict[str, dict[str, float]] = {}
    for p in ("nearest", "same_time"):
        rows[p] = {}
        for stage in args.stages:
            rows[p].update(_evaluate(stage, args.ckpt, args.config, p, args.extra))
    print(f"\ncheckpoint {args.ckpt} (trained with pairing: {trained})")
    cost = {}
    for stage in args.stages:
        split, names = STAGES[stage]
        keys = [k for k in names if all(k in r for r in rows.values())]
        print(f"{'pairing':<10} {split + ' n':>8} " + " ".join(f"{k:>18}" for k in keys))
        for p, r in rows.items():
            print(f"{p:<10} {r[split + '_samples']:>8} " + " ".join(f"{r[k]:>18.4f}" for k in keys))
        for k in keys:
            cost[k] = rows["same_time"][k] - rows["nearest"][k]
    print("same_time - nearest: " + ", ".join(f"{k} {v:+.4f}" for k, v in cost.items()))
    out = {
        "ckpt": args.ckpt,
        "trained_pairing": trained,
        "configs": args.config,
        "stages": args.stages,
        "by_pairing": rows,
        "same_time_minus_nearest": cost,
    }
    data = {"ckpt": args.ckpt}
    if "--data.init_args.sources" in args.extra[:-1]:  # the logs, when given on the command line
        data["sources"] = args.extra[args.extra.index("--data.init_args.sources") + 1]
    write_result(args.out, out, args=args, data=data)
    print(f"wrote {args.out}")
    return 0
