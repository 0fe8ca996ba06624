"""Sweep overhead: what a trial costs beyond its training, and 2 workers against 1.

1. A ``--trials``-cell sweep through the real driver (one worker, SQLite Optuna and MLflow) of
   the cpu_smoke network on the synthetic datamodule (``--n-train`` samples, ``--epochs``): from
   each trial's time stamps, its phases (worker bookkeeping, interpreter and imports, CLI parse,
   trainer set-up, training, teardown, test of the best checkpoint, exit). Overhead = trial wall
   time - training time, as a ratio to this training and to a ``--reference-train-s`` one.
2. Wall time of the shipped ``smoke`` spec (4 tiny trials) with 1 and with 2 workers.
3. ``--study NAME``: the same phases from the completed trials of a study that ran for real.

    python bench/bench_sweep.py [--n-train 1024 --epochs 2 --trials 3 --reference-train-s 120]
    python bench/bench_sweep.py --study ablation_cls5-cpu_smoke [--storage sqlite:///registry/optuna.db]

Writes bench/results/sweep.json (3.: sweep_<study>.json), with the load average; run with
OMP_NUM_THREADS=1 on a small shared machine.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import platform
import statistics
import sys
import tempfile
from pathlib import Path

import optuna
import yaml

import _common as bc
from vinet_lightning.config import conf_path
from vinet_lightning.sweep.driver import run_sweep

RESULTS = bc.RESULTS / "sweep.json"


@contextlib.contextmanager
def _in_temp(prefix: str):
    """A fresh temporary folder as the working directory (the sweep's registry/ goes there)."""
    cwd = os.getcwd()
    with tempfile.TemporaryDirectory(prefix=prefix) as tmp:
        os.chdir(tmp)
        try:
            yield Path(tmp)
        finally:
            os.chdir(cwd)


def _spec(directory: Path, n_train: int, epochs: int, trials: int) -> Path:
    spec = {
        "description": "bench: cpu_smoke network on synthetic data",
        "base": [str(conf_path("experiment", "synthetic.yaml"))],
        "fixed": {
            "trainer.max_epochs": epochs,
            "trainer.enable_model_summary": False,
            "trainer.logger.init_args.log_model": True,
            "model.net.backbone": "mobilenetv3_small_050",
            "model.net.patch_size": 128,
            "model.net.head_hidden": 128,
            "data.init_args.patch_size": 128,
            "data.init_args.batch_size": 32,
            "data.init_args.n_train": n_train,
            "data.init_args.n_val": max(64, n_train // 8),
            "data.init_args.n_test": max(64, n_train // 8),
        },
        "grid": {"model.net.shared_dim": [256, 128, 64, 32][:trials]},
        "seeds": [0],
        "objective": {"metric": "val/acc", "direction": "maximize"},
        "intermediate": "val/acc",
        "table": {"rows": ["model.net.shared_dim"], "metrics": ["val/acc", "test/acc_unknown"]},
    }
    path = directory / "bench_overhead.yaml"
    path.write_text(yaml.safe_dump(spec, sort_keys=False), encoding="utf-8")
    return path


def _phases(t: dict[str, float]) -> dict[str, float]:
    test = t.get("test_end", t["fit_end"]) - t["fit_end"]
    return {
        "worker_bookkeeping_s": t["spawn"] - t["claim"],
        "interpreter_and_imports_s": t["imported"] - t["spawn"],
        "cli_parse_and_instantiate_s": t["fit_start"] - t["imported"],
        "trainer_setup_s": t["train_start"] - t["fit_start"],
        "training_s": t["train_end"] - t["train_start"],
        "fit_teardown_s": t["fit_end"] - t["train_end"],
        "test_best_ckpt_s": test,
        "finish_and_exit_s": t["exit"] - t.get("test_end", t["fit_end"]),
    }


def overhead(args: argparse.Namespace) -> dict:
    with _in_temp("bench-sweep-") as tmp:
        spec = _spec(tmp, args.n_train, args.epochs, args.trials)
        out, wall = bc.timed(run_sweep, str(spec), progress=False)
        storage = f"sqlite:///{tmp / 'registry/optuna.db'}"
        study = optuna.load_study(study_name=out["study"], storage=storage)
    out = _summarise(study)
    med = out["median"]
    med["overhead_ratio_at_reference"] = med["overhead_s"] / args.reference_train_s
    med["sweep_wall_s"] = wall
    med["sweep_fixed_cost_s"] = wall - sum(p["trial_wall_s"] for p in out["trials"])
    return out


def _summarise(study: optuna.Study) -> dict:
    """Median phases of the study's completed trials (those that ran a training)."""
    per = []
    for t in study.get_trials():
        if t.state.name != "COMPLETE" or "train_start" not in t.user_attrs.get("times", {}):
            continue
        ph = _phases(t.user_attrs["times"])
        trial_s = t.user_attrs["times"]["exit"] - t.user_attrs["times"]["claim"]
        ph["trial_wall_s"] = trial_s
        ph["overhead_s"] = trial_s - ph["training_s"]
        per.append(ph)
    keys = per[0].keys()
    med = {k: statistics.median(p[k] for p in per) for k in keys}
    med["overhead_ratio"] = med["overhead_s"] / med["training_s"]
    # the same without the test pass (a trial's own evaluation, not bookkeeping)
    ex_test = med["overhead_s"] - med["test_best_ckpt_s"]
    med["overhead_ratio_excluding_test"] = ex_test / med["training_s"]
    return {"median": med, "trials": per}


def real_study(name: str, storage: str, out: Path) -> int:
    study = optuna.load_study(study_name=name, storage=storage)
    ov = _summarise(study)
    bc.show(f"study {name}, median of {len(ov['trials'])} trials", ov["median"])
    res = {"study": name, "storage": storage, "overhead": ov}
    res.update(load_avg=os.getloadavg()[0], cpu_count=os.cpu_count())
    bc.write(out, res, args={"study": name, "storage": storage}, data=storage)
    return 0


def workers(n: int) -> float:
    with _in_temp(f"bench-sweep-w{n}-"):
        return bc.timed(run_sweep, "smoke", workers=n, progress=False, table=False)[1]


def main() -> int:
    p = bc.parser(__doc__, RESULTS)
    p.add_argument("--n-train", type=int, default=1024)
    p.add_argument("--epochs", type=int, default=2)
    p.add_argument("--trials", type=int, default=3)
    ref_help = "training time of cpu_smoke on the simulated dataset (README: about 2 minutes)"
    p.add_argument("--reference-train-s", type=float, default=120.0, help=ref_help)
    p.add_argument("--skip-workers", action="store_true")
    p.add_argument("--study", help="read the phases of this study's trials instead of running")
    p.add_argument("--storage", default="sqlite:///registry/optuna.db")
    args = p.parse_args()
    if args.study:
        out = Path(args.out).with_name(f"sweep_{args.study}.json")
        return real_study(args.study, args.storage, out)
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    load0 = os.getloadavg()[0]
    ov = overhead(args)
    bc.show(f"per trial, median of {len(ov['trials'])}", ov["median"])
    result = {
        "overhead": ov,
        "settings": vars(args),
        "load_avg_start": load0,
        "cpu_count": os.cpu_count(),
        "python": platform.python_version(),
        "platform": platform.platform(),
        "omp_num_threads": os.environ.get("OMP_NUM_THREADS"),
    }
    if not args.skip_workers:
        w1, w2 = workers(1), workers(2)
        result["smoke_wall_s"] = {"workers_1": w1, "workers_2": w2, "speedup": w1 / w2}
        bc.show("smoke spec (4 trials), wall s", result["smoke_wall_s"])
    result["load_avg_end"] = os.getloadavg()[0]
    bc.write(args.out, result, args=args, seed=0)
    return 0


if __name__ == "__main__":
    sys.exit(main())
