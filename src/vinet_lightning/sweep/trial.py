"""One trial's training, in its own process: ``python -m vinet_lightning.sweep.trial JOB.json``.

The worker writes the job (command, CLI arguments, study, trial id, MLflow run id) and waits;
this process runs the real training CLI (``fit``, then ``test`` of the best checkpoint when a test
metric is wanted, or ``svm``) with :class:`~.reporter.TrialReporter` added and one checkpoint
kept (:func:`keep_best_weights_only`), and writes
``result.json`` atomically: state, metrics, reason, time stamps. A crash here cannot take the
sweep down; the worker turns a missing result into a failed trial with the log's last lines.
"""

from __future__ import annotations

import ctypes
import json
import os
import signal
import sys
import time
import traceback
from pathlib import Path
from typing import Any

T0 = time.time()
#: the training CLI's parser state, built once by the pre-forked launcher (sweep/zygote.py)
PREBUILT: tuple[Any, dict] | None = None
os.environ.setdefault("JSONARGPARSE_DEPRECATION_WARNINGS", "off")

__all__ = ["keep_best_weights_only", "main", "run_job"]


def _die_with_parent(parent_pid: int) -> None:
    """Linux: get SIGKILL when the worker dies (SIGKILL included), so no training is orphaned."""
    try:
        libc = ctypes.CDLL("libc.so.6", use_errno=True)
        libc.prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    except OSError:
        pass
    if os.getppid() != parent_pid:  # it died before the line above
        raise SystemExit(3)


def _floats(metrics: dict[str, Any]) -> dict[str, float]:
    out = {}
    for k, v in metrics.items():
        try:
            out[str(k)] = float(v)
        except (TypeError, ValueError):
            continue
    return out


def keep_best_weights_only(callbacks: list) -> None:
    """A sweep trial keeps one checkpoint: its best epoch, weights only (no optimizer state, no
    ``last.ckpt``); the MLflow logger logs it as the run's ``best/best.ckpt`` artifact, the copy
    ``registry register --study --best`` reads, and the worker empties the run folder after."""
    from lightning.pytorch.callbacks import ModelCheckpoint

    for cb in callbacks:
        if isinstance(cb, ModelCheckpoint):
            cb.save_last = False
            cb.save_weights_only = True
            if cb.monitor:  # the best epoch only
                cb.save_top_k = 1


def _fit(job: dict, reporter: Any) -> dict[str, Any]:
    from vinet_lightning.lit.cli import VINetCLI, cli

    class SweepTrialCLI(VINetCLI):
        def setup_parser(self, add_subcommands: bool, main_kwargs: dict, sub_kwargs: dict) -> None:
            if PREBUILT is not None and add_subcommands:  # built once in the trial launcher
                self.parser, state = PREBUILT
                for name, value in state.items():
                    setattr(self, name, value)
                return
            super().setup_parser(add_subcommands, main_kwargs, sub_kwargs)

        def _instantiate_trainer(self, config: dict, callbacks: list) -> Any:
            trainer = super()._instantiate_trainer(config, [*callbacks, reporter])
            keep_best_weights_only(trainer.callbacks)
            return trainer

    times: dict[str, float] = {"imported": time.time()}
    c = cli(["fit", *job["args"]], cli_class=SweepTrialCLI)
    trainer = c.trainer
    metrics = _floats(trainer.callback_metrics)
    ckpt = trainer.checkpoint_callback
    if ckpt is not None and getattr(ckpt, "monitor", None) and ckpt.best_model_score is not None:
        metrics[ckpt.monitor] = float(ckpt.best_model_score)  # the epoch the test uses
    state = "pruned" if reporter.pruned_at is not None else "complete"
    if state == "complete" and job.get("need_test"):
        times["test_start"] = time.time()
        path = ckpt.best_model_path if ckpt is not None and ckpt.best_model_path else None
        trainer.test(c.model, datamodule=c.datamodule, ckpt_path=path, verbose=False)
        metrics.update({k: v for k, v in _floats(trainer.callback_metrics).items() if "test" in k})
        times["test_end"] = time.time()
    return {"state": state, "metrics": metrics, "times": {**times, **reporter.times}}


def _svm(job: dict) -> dict[str, Any]:
    from vinet_lightning.lit.svm_run import run_svm
    from vinet_lightning.sweep.tracking import client

    times = {"imported": time.time()}
    run_svm(list(job["args"]))
    times["train_end"] = time.time()
    run = client().get_run(job["mlflow_run_id"])
    return {"state": "complete", "metrics": dict(run.data.metrics), "times": times}


_SIGNALLED: list[int] = []


def _on_signal(signum: int, frame: Any) -> None:
    _SIGNALLED.append(signum)
    raise KeyboardInterrupt


def run_job(job: dict) -> dict[str, Any]:
    """Run the trial's training; return its result (never raises for a training's failure)."""
    from vinet_lightning.sweep.reporter import TrialReporter

    # Lightning turns Ctrl-C into a graceful stop and exit(1): remember that it was a signal
    signal.signal(signal.SIGINT, _on_signal)
    signal.signal(signal.SIGTERM, _on_signal)

    reporter = None
    try:
        if job["command"] == "svm":
            res = _svm(job)
        else:
            import optuna

            from vinet_lightning.sweep.storage import open_storage
            from vinet_lightning.sweep.study import build_pruner

            optuna.logging.set_verbosity(optuna.logging.WARNING)
            study = optuna.load_study(
                study_name=job["study"],
                storage=open_storage(job["storage"]),
                pruner=build_pruner(job["pruner"]),
                sampler=optuna.samplers.RandomSampler(),
            )
            trial = optuna.trial.Trial(study, job["trial_id"])
            reporter = TrialReporter(
                trial, job.get("intermediate"), bool(job.get("prune")), job["parent_pid"]
            )
            res = _fit(job, reporter)
        if reporter is not None and reporter.pruned_at is not None:
            res["reason"] = f"pruned at epoch {reporter.pruned_at} ({job.get('intermediate')})"
    except KeyboardInterrupt:
        res = {"state": "failed", "kind": "interrupted", "reason": "interrupted (Ctrl-C)"}
    except BaseException as exc:  # the training's error becomes the trial's reason
        from vinet_lightning.errors import UserError

        if _SIGNALLED:
            res = {"state": "failed", "kind": "interrupted", "reason": "interrupted (signal)"}
        elif isinstance(exc, SystemExit) and exc.code in (0, None):
            res = {"state": "failed", "kind": "error", "reason": "training exited early"}
        elif isinstance(exc, UserError):
            res = {"state": "failed", "kind": "error", "reason": f"error: {exc}"}
        else:
            tb = traceback.format_exception(type(exc), exc, exc.__traceback__)
            last = "".join(tb[-3:]).strip().splitlines()
            reason = f"{type(exc).__name__}: {exc}".strip()
            res = {"state": "failed", "kind": "error", "reason": reason, "traceback": last[-12:]}
            traceback.print_exc()
    res.setdefault("times", {})["process_start"] = T0
    res["times"]["end"] = time.time()
    return res


def main(argv: list[str] | None = None) -> int:
    """Entry point: read the job file, run it, write ``job['result']`` atomically."""
    args = sys.argv[1:] if argv is None else argv
    job = json.loads(Path(args[0]).read_text(encoding="utf-8"))
    _die_with_parent(int(job["parent_pid"]))
    if job.get("threads"):
        import torch

        torch.set_num_threads(int(job["threads"]))
    res = run_job(job)
    from vinet_lightning.atomic import atomic_write_json

    atomic_write_json(job["result"], res)
    return 0 if res["state"] != "failed" else 1


if __name__ == "__main__":
    code = main()
    # the result is written and every MLflow call was synchronous: skip the interpreter's
    # teardown (seconds of module and thread finalizers per trial, measured by bench_sweep.py)
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)
