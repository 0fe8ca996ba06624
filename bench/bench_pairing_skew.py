"""What the train/robot pairing skew costs: one model's test accuracy on ``nearest`` samples (the
IMU window of when the robot is over the patch, what every shipped experiment trains with) and
on ``same_time`` samples (the window ending at the frame: all the robot can compute).

The same checkpoint is tested twice through the training CLI (``python -m vinet_lightning test``)
with only ``--data.init_args.pairing`` changed; both sample sets come from the same logs and
preprocessing otherwise (each pairing has its own cache entry).

    python bench/bench_pairing_skew.py --ckpt runs/cls5/checkpoints/best.ckpt \\
        --config conf/experiment/cls5.yaml --config conf/profile/cpu_smoke.yaml [-- EXTRA CLI ARGS]

Prints a table and writes bench/results/pairing_skew.json (with provenance).
"""

from __future__ import annotations

import argparse
import os
import sys

os.environ.setdefault("JSONARGPARSE_DEPRECATION_WARNINGS", "off")

METRICS = ("test/acc", "test/balanced_acc", "test/acc_unknown", "test/acc_known")


def _test(ckpt: str, configs: list[str], pairing: str, extra: list[str]) -> dict[str, float]:
    from vinet_lightning.lit.cli import cli

    args = ["test"]
    for c in configs:
        args += ["--config", c]
    args += ["--ckpt_path", ckpt, "--data.init_args.pairing", pairing, "--trainer.logger", "false",
             "--trainer.enable_progress_bar", "false", *extra]  # fmt: skip
    run = cli(args, run=True)
    metrics = {k: float(v) for k, v in run.trainer.callback_metrics.items() if k in METRICS}
    dm = run.datamodule
    metrics["samples"] = len(dm.split_rows.get("test", ())) if hasattr(dm, "split_rows") else -1
    return metrics


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    ap.add_argument("--ckpt", required=True, help="a checkpoint of `python -m vinet_lightning fit`")
    ap.add_argument("--config", action="append", required=True, help="the run's config(s)")
    ap.add_argument("--out", default="bench/results/pairing_skew.json")
    ap.add_argument("extra", nargs="*", help="after --: more CLI arguments for both tests")
    args = ap.parse_args()

    from vinet_lightning.lit.checkpoint import read_checkpoint_dict, spec_from_checkpoint
    from vinet_lightning.provenance import write_result

    spec = spec_from_checkpoint(read_checkpoint_dict(args.ckpt, "--ckpt"), f"--ckpt {args.ckpt}")
    trained = spec.pairing if spec is not None else "unknown"
    rows = {p: _test(args.ckpt, args.config, p, args.extra) for p in ("nearest", "same_time")}
    print(f"\ncheckpoint {args.ckpt} (trained with pairing: {trained})")
    keys = [k for k in METRICS if all(k in r for r in rows.values())]
    print(f"{'pairing':<10} {'samples':>8} " + " ".join(f"{k.split('/')[1]:>14}" for k in keys))
    for p, r in rows.items():
        print(f"{p:<10} {r['samples']:>8} " + " ".join(f"{r[k]:>14.4f}" for k in keys))
    if "test/acc" in keys:
        print(
            f"cost of the robot's pairing: {rows['same_time']['test/acc'] - rows['nearest']['test/acc']:+.4f} acc"
        )
    out = {"ckpt": args.ckpt, "trained_pairing": trained, "configs": args.config,
           "by_pairing": rows}  # fmt: skip
    write_result(args.out, out, args=args, data=[args.ckpt])
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
