"""A sweep worker: claim a trial, run its training in a subprocess, keep its heartbeat, tell.

Many workers (threads here, processes on other machines) share one study; each runs the same
loop until no trial is left to start and none is running anywhere (a running one may die, and
its cell comes back). ``stop`` (Ctrl-C) interrupts the running training, which the next run of
the same command reruns.
"""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import mlflow
import optuna
from optuna.trial import TrialState

from vinet_lightning.config import repo_root
from vinet_lightning.errors import UserError
from vinet_lightning.sweep import tracking
from vinet_lightning.sweep.row_checks import SETTINGS_ATTR, trial_settings
from vinet_lightning.sweep.spec import SweepSpec, cli_value
from vinet_lightning.sweep.storage import public_url
from vinet_lightning.sweep.study import cell_of, check_data, claim_next
from vinet_lightning.sweep.zygote import Zygote

__all__ = ["SweepContext", "Worker", "drop_checkpoints", "trial_args"]

#: seconds a training gets to stop after Ctrl-C before it is killed
STOP_GRACE_S = 60


@dataclass
class SweepContext:
    """What every worker of one ``run`` shares."""

    spec: SweepSpec
    study: optuna.Study
    storage_url: str
    profile: str | None
    parent_run_id: str
    runs_dir: Path
    threads: int = 1
    stop: threading.Event = field(default_factory=threading.Event)
    log: Any = print


def _config_path(path: str) -> str:
    p = Path(path)
    if p.is_absolute() or p.exists():
        return str(p)
    alt = repo_root() / p
    return str(alt) if alt.exists() else str(p)


def trial_args(
    spec: SweepSpec,
    profile: str | None,
    params: dict[str, Any],
    seed: int | None,
    managed: dict[str, Any] | None = None,
) -> list[str]:
    """The training CLI's arguments of one trial: ``--config`` files first, then ``--key value``."""
    args: list[str] = []
    for f in spec.configs_for(params, profile):
        args += ["--config", _config_path(f)]
    settings = spec.settings_for(params, seed)
    settings.update(managed or {})
    for key, value in settings.items():
        args += [f"--{key}", cli_value(value)]
    return args


def drop_checkpoints(trial_dir: Path) -> int:
    """Delete every checkpoint of an ended trial's run folder (its best weights are the MLflow
    run's artifact; a lost or interrupted trial reruns its cell); returns the bytes freed."""
    freed = 0
    for f in trial_dir.rglob("*.ckpt"):
        freed += f.stat().st_size
        f.unlink()
    return freed


def suggest_search(trial: optuna.Trial, spec: SweepSpec) -> dict[str, Any]:
    """Sample the search space of a TPE/random sweep for ``trial``."""
    out: dict[str, Any] = {}
    for name, d in spec.search.items():
        if d.kind == "float":
            out[name] = trial.suggest_float(name, d.low, d.high, log=d.log, step=d.step)
        elif d.kind == "int":
            step = int(d.step or 1)
            out[name] = trial.suggest_int(name, int(d.low), int(d.high), log=d.log, step=step)
        else:
            out[name] = trial.suggest_categorical(name, list(d.choices))
    return out


def _label(params: dict[str, Any], seed: int | None) -> str:
    parts = [f"{k.rsplit('.', 1)[-1]}={v}" for k, v in params.items()]
    if seed is not None:
        parts.append(f"seed={seed}")
    return ",".join(parts)


def _tail(path: Path, n: int = 15) -> list[str]:
    try:
        return path.read_text(encoding="utf-8", errors="replace").splitlines()[-n:]
    except OSError:
        return []


class Worker(threading.Thread):
    """One worker loop (a thread of ``sweep run``; its trainings are subprocesses)."""

    def __init__(self, ctx: SweepContext, index: int, launcher: Zygote | None = None) -> None:
        super().__init__(name=f"sweep-worker-{index}", daemon=True)
        self.ctx = ctx
        self.index = index
        self.done = 0
        self.error: BaseException | None = None
        self._mlflow: mlflow.MlflowClient | None = None
        self._zygote: Zygote | None = launcher

    @property
    def mlflow(self) -> mlflow.MlflowClient:
        """This worker's MLflow client."""
        if self._mlflow is None:
            self._mlflow = tracking.client()
        return self._mlflow

    def run(self) -> None:
        """Claim and run trials until none is left anywhere (or ``stop``)."""
        try:
            self._loop()
        except BaseException as exc:  # reported by the driver
            self.error = exc
        finally:
            if self._zygote is not None:
                self._zygote.close()

    def _loop(self) -> None:
        ctx = self.ctx
        while not ctx.stop.is_set():
            trial = claim_next(ctx.study, ctx.spec)
            if trial is None:
                running = ctx.study.get_trials(deepcopy=False, states=(TrialState.RUNNING,))
                if not running:
                    return
                # another worker's trial may still die and come back: wait for it
                ctx.stop.wait(min(5.0, ctx.spec.heartbeat_interval))
                continue
            self.run_trial(trial)
            self.done += 1

    def run_trial(self, trial: optuna.Trial) -> str:
        """Run one claimed trial to its end in Optuna; returns its final state name."""
        ctx, spec = self.ctx, self.ctx.spec
        storage = ctx.study._storage
        storage.record_heartbeat(trial._trial_id)
        t_claim = time.time()
        if spec.is_grid:
            cell = cell_of(trial, spec)
            params, seed = cell.params, cell.seed
        else:
            params, seed = suggest_search(trial, spec), spec.seeds[0]
        label = _label(params, seed)
        trial_dir = (ctx.runs_dir / f"trial_{trial.number:04d}").resolve()
        trial_dir.mkdir(parents=True, exist_ok=True)
        run_id = tracking.create_trial_run(
            self.mlflow,
            ctx.parent_run_id,
            ctx.study.study_name,
            trial.number,
            public_url(ctx.storage_url),
            f"{ctx.study.study_name}-t{trial.number}",
            {**params, "seed": seed},
        )
        trial.set_user_attr("mlflow_run_id", run_id)
        trial.set_user_attr("worker", f"{socket.gethostname()}:{os.getpid()}:{self.index}")
        trial.set_user_attr("label", label)
        managed = {
            "trainer.default_root_dir": str(trial_dir),
            "trainer.logger.init_args.run_id": run_id,
            "trainer.logger.init_args.experiment_name": spec.experiment,
            "trainer.enable_progress_bar": False,
        }
        metrics_wanted = {spec.metric, *spec.table.metrics}
        job = {
            "command": spec.command_for(params),
            "args": trial_args(spec, ctx.profile, params, seed, managed),
            "storage": ctx.storage_url,
            "study": ctx.study.study_name,
            "trial_id": trial._trial_id,
            "trial_number": trial.number,
            "intermediate": spec.intermediate,
            "prune": spec.pruner.get("type", "none") != "none",
            "pruner": spec.pruner,
            "need_test": any(m.startswith("test/") for m in metrics_wanted),
            "mlflow_run_id": run_id,
            "result": str(trial_dir / "result.json"),
            "parent_pid": os.getpid(),
            "threads": ctx.threads,
        }
        trial.set_user_attr(
            SETTINGS_ATTR, trial_settings(job["command"], job["args"], seed, managed)
        )
        job_path = trial_dir / "job.json"
        result_path = Path(job["result"])
        result_path.unlink(missing_ok=True)
        log_path = trial_dir / "trial.log"
        zygote = self._launcher()
        if zygote is not None:
            job["parent_pid"] = zygote.pid
        job_path.write_text(json.dumps(job, indent=2) + "\n", encoding="utf-8")
        ctx.log(f"[worker {self.index}] trial {trial.number} started: {label}")
        t_spawn = time.time()
        if zygote is not None:
            pid = zygote.start(job_path, log_path)
            rc = self._wait_forked(zygote, pid, storage, trial._trial_id, spec.heartbeat_interval)
        else:
            with log_path.open("w", encoding="utf-8") as log:
                proc = subprocess.Popen(
                    [sys.executable, "-m", "vinet_lightning.sweep.trial", str(job_path)],
                    stdout=log,
                    stderr=subprocess.STDOUT,
                    env={**os.environ, "PYTHONUNBUFFERED": "1"},
                )
                rc = self._wait(proc, storage, trial._trial_id, spec.heartbeat_interval)
        t_exit = time.time()
        res: dict[str, Any] = {}
        if result_path.is_file():
            try:
                res = json.loads(result_path.read_text(encoding="utf-8"))
            except ValueError:
                res = {}
        if not res:
            how = f"killed by signal {-rc}" if rc < 0 else f"exit status {rc}"
            kind = "interrupted" if ctx.stop.is_set() else "error"
            res = {"state": "failed", "kind": kind, "reason": f"training {how} without a result"}
            res["traceback"] = _tail(log_path)
        if ctx.stop.is_set() and res.get("state") == "failed":
            res["kind"] = "interrupted"
        drop_checkpoints(trial_dir)
        return self._finish(trial, res, run_id, log_path, t_claim, t_spawn, t_exit)

    def _launcher(self) -> Zygote | None:
        """This worker's pre-forked trial launcher (started on first use), or None where trials
        start as plain subprocesses (``VINET_SWEEP_FORK=0``, or not Linux)."""
        if os.environ.get("VINET_SWEEP_FORK", "1") == "0" or not sys.platform.startswith("linux"):
            return None
        if self._zygote is not None and self._zygote.alive():
            return self._zygote
        self.ctx.runs_dir.mkdir(parents=True, exist_ok=True)
        try:
            self._zygote = Zygote(self.ctx.runs_dir / f"launcher_{os.getpid()}_{self.index}.log")
        except (OSError, RuntimeError) as exc:
            self.ctx.log(f"[worker {self.index}] no pre-forked launcher ({exc}); plain processes")
            self._zygote = None
        return self._zygote

    def _wait_forked(
        self, zygote: Zygote, pid: int, storage: Any, trial_id: int, every: float
    ) -> int:
        last_beat, stop_sent = time.time(), None
        while True:
            rc = zygote.poll(pid, timeout=0.2)
            if rc is not None:
                return rc
            now = time.time()
            if now - last_beat >= every:
                storage.record_heartbeat(trial_id)
                last_beat = now
            if self.ctx.stop.is_set():
                try:
                    if stop_sent is None:
                        os.kill(pid, signal.SIGINT)
                        stop_sent = now
                    elif now - stop_sent > STOP_GRACE_S:
                        os.kill(pid, signal.SIGKILL)
                except ProcessLookupError:
                    pass

    def _wait(self, proc: subprocess.Popen, storage: Any, trial_id: int, every: float) -> int:
        last_beat, stop_sent = time.time(), None
        while True:
            try:
                return proc.wait(timeout=0.2)
            except subprocess.TimeoutExpired:
                pass
            now = time.time()
            if now - last_beat >= every:
                storage.record_heartbeat(trial_id)
                last_beat = now
            if self.ctx.stop.is_set():
                if stop_sent is None:
                    proc.send_signal(signal.SIGINT)
                    stop_sent = now
                elif now - stop_sent > STOP_GRACE_S:
                    proc.kill()

    def _finish(
        self,
        trial: optuna.Trial,
        res: dict[str, Any],
        run_id: str,
        log_path: Path,
        t_claim: float,
        t_spawn: float,
        t_exit: float,
    ) -> str:
        spec, study = self.ctx.spec, self.ctx.study
        metrics = {k: float(v) for k, v in (res.get("metrics") or {}).items()}
        state = res.get("state", "failed")
        value = metrics.get(spec.metric)
        if state == "complete" and value is None:
            state = "failed"
            res["kind"] = "error"
            res["reason"] = (
                f"objective metric {spec.metric!r} was not logged by this training "
                f"(logged: {sorted(metrics)[:20]})"
            )
        refused = None
        if state == "complete" and trial.user_attrs.get("cell") is not None:
            refused = check_data(study, str(trial.user_attrs["cell"]), self._data_of(run_id))
            if refused:
                state, res["kind"], res["reason"] = "failed", "error", refused
        times = dict(res.get("times") or {})
        times.update({"claim": t_claim, "spawn": t_spawn, "exit": t_exit})
        try:
            trial.set_user_attr("metrics", metrics)
            trial.set_user_attr("times", times)
            trial.set_user_attr("log", str(log_path))
            if state != "complete":
                trial.set_user_attr("fail_reason", str(res.get("reason", ""))[:2000])
            if state == "failed":
                trial.set_user_attr("fail_kind", res.get("kind", "error"))
                if res.get("traceback"):
                    trial.set_user_attr("traceback", list(res["traceback"])[-12:])
            if state == "complete":
                study.tell(trial, value)
            elif state == "pruned":
                study.tell(trial, state=TrialState.PRUNED)
            else:
                study.tell(trial, state=TrialState.FAIL)
        except optuna.exceptions.UpdateFinishedTrialError:
            # another worker found this one's heartbeat too old and failed it; its cell reruns
            self.ctx.log(f"[worker {self.index}] trial {trial.number} was failed by another worker")
            state = "failed"
        status = {"complete": "FINISHED", "pruned": "FINISHED"}.get(state, "FAILED")
        if state == "failed" and res.get("kind") == "interrupted":
            status = "KILLED"
        if state == "pruned":
            try:
                self.mlflow.set_tag(run_id, "optuna.state", "PRUNED")
            except mlflow.exceptions.MlflowException:
                pass
        tracking.close_run(self.mlflow, run_id, status, res.get("reason", ""))
        shown = f"{spec.metric}={value:.4f}" if value is not None and state != "failed" else ""
        reason = "" if state == "complete" else f" ({res.get('reason', '')})"
        self.ctx.log(f"[worker {self.index}] trial {trial.number} {state} {shown}{reason}")
        if refused:
            raise UserError(refused)
        return state

    def _data_of(self, run_id: str) -> str | None:
        """The dataset fingerprint the trial's training tagged its MLflow run with, or None."""
        try:
            return self.mlflow.get_run(run_id).data.tags.get("data_fingerprint")
        except mlflow.exceptions.MlflowException:
            return None
