"""``run``, ``status``, ``prune``, ``table`` of a sweep: one command for one worker or many."""

from __future__ import annotations

import os
import signal
import sys
import threading
import time
from collections import Counter
from pathlib import Path
from typing import Any

import optuna
from optuna.trial import TrialState

from vinet_lightning.errors import UserError
from vinet_lightning.sweep import disk, tracking
from vinet_lightning.sweep.plots import write_plots
from vinet_lightning.sweep.prune import PruneResult, prune_study
from vinet_lightning.sweep.results import write_tables
from vinet_lightning.sweep.selection import resolve
from vinet_lightning.sweep.spec import SweepSpec, load_spec
from vinet_lightning.sweep.storage import open_storage, public_url, resolve_url, study_lock
from vinet_lightning.sweep.study import open_study
from vinet_lightning.sweep.validate import validate_spec
from vinet_lightning.sweep.worker import SweepContext, Worker
from vinet_lightning.sweep.zygote import Zygote

__all__ = ["prune", "render", "run_sweep", "status", "study_name_for"]


def study_name_for(spec: SweepSpec, profile: str | None, study: str | None) -> str:
    """``--study``, else the spec's file stem (``-<profile>`` added for a profile other than the
    spec's own, so a cpu_smoke try never mixes into the real study)."""
    if study:
        return study
    if profile and profile != spec.profile:
        return f"{spec.name}-{profile}"
    return spec.name


def _profile(spec: SweepSpec, profile: str | None) -> str | None:
    if profile in ("none", ""):
        return None
    return profile or spec.profile


def _load(spec_name: str, storage: str | None, study: str | None, profile: str | None, hb: bool):
    spec = load_spec(spec_name)
    prof = _profile(spec, profile)
    name = study_name_for(spec, prof, study)
    url = resolve_url(storage)
    st = open_storage(url, spec.heartbeat_interval if hb else None, spec.grace_period)
    spec, picks = resolve(spec, st, lambda chooser: study_name_for(chooser, prof, None))
    for pick in picks.values():
        means = ", ".join(f"{o} {m:.4f}" for o, m in pick["mean"].items())
        print(f"select {pick['where']}: {means} -> {pick['chosen']}")
    return spec, prof, name, url, st


def _mlflow_client():
    try:
        try:
            c = tracking.client()
            c.search_experiments(max_results=1)
        except Exception:  # a fresh database being created by another process: once more
            time.sleep(2.0)
            c = tracking.client()
            c.search_experiments(max_results=1)
    except Exception as exc:  # a tracking server that is down or a bad URI: the user's to fix
        raise UserError(
            f"MLflow tracking {os.environ.get('MLFLOW_TRACKING_URI', 'sqlite:///registry/mlflow.db')}"
            f" cannot be reached ({str(exc).splitlines()[0] if str(exc) else type(exc).__name__})"
        ) from None
    return c


def _close_lost_runs(study: optuna.Study, c: Any) -> None:
    """MLflow runs of trials that died with their worker: KILLED, not RUNNING forever."""
    for t in study.get_trials(deepcopy=False, states=(TrialState.FAIL,)):
        if "fail_kind" not in t.user_attrs and t.user_attrs.get("mlflow_run_id"):
            try:
                if c.get_run(t.user_attrs["mlflow_run_id"]).info.status == "RUNNING":
                    tracking.close_run(
                        c, t.user_attrs["mlflow_run_id"], "KILLED", "worker lost (no heartbeat)"
                    )
            except Exception:  # another tracking server's run
                continue


def render(
    study: optuna.Study, spec: SweepSpec, results_dir: Path, c: Any | None, finished: bool
) -> list[Path]:
    """Write tables and plots to ``results_dir/<study>/``; log them to the parent run."""
    out = Path(results_dir) / study.study_name
    files = write_tables(study, spec, out) + write_plots(study, spec, out)
    parent = study.user_attrs.get(tracking.PARENT_ATTR)
    if c is not None and parent:
        try:
            tracking.log_results(c, parent, files, finished)
        except Exception as exc:  # the tables are on disk; say why MLflow has no copy
            print(f"warning: results not logged to MLflow run {parent}: {exc}")
    return files


def _stop_on_signals(ctx: SweepContext) -> None:
    """Ctrl-C and SIGTERM stop the sweep cleanly (the running trainings are interrupted, their
    trials failed as ``interrupted``; a second Ctrl-C stops waiting for them). Installed also
    where SIGINT came in ignored (a background job of a script) or SIGTERM would kill at once.
    The handler only sets ``ctx.stop``: an exception raised inside ``Thread.join`` can leave a
    running thread looking stopped."""

    def handler(signum: int, frame: Any) -> None:
        if ctx.stop.is_set():
            raise KeyboardInterrupt
        ctx.stop.set()
        ctx.log("interrupted: stopping the running trainings (their cells rerun next time)")

    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, handler)
        signal.signal(signal.SIGTERM, handler)


def _fork_launchers(n: int) -> list[Zygote]:
    if os.environ.get("VINET_SWEEP_FORK", "1") == "0" or not sys.platform.startswith("linux"):
        return []
    import vinet_lightning.sweep.trial as trial_mod
    from vinet_lightning.lit.cli import build_parser_state

    trial_mod.PREBUILT = build_parser_state()
    out = []
    try:
        for _ in range(n):
            out.append(Zygote.fork_here())
    except (OSError, RuntimeError) as exc:  # workers start their own (or plain processes)
        print(f"warning: no pre-forked trial launcher ({exc})", file=sys.stderr)
    return out


def run_sweep(
    spec_name: str,
    storage: str | None = None,
    workers: int = 1,
    study: str | None = None,
    profile: str | None = None,
    results_dir: str | Path = "sweeps/results",
    runs_dir: str | Path = "runs/sweeps",
    table: bool = True,
    progress: bool = True,
    force: bool = False,
) -> dict[str, Any]:
    """Validate, then work on the study until nothing is left to run; render its table.

    Every check (spec, CLI keys, metrics, data, storage, MLflow) happens before any trial runs.
    Ctrl-C stops the running trainings (their cells rerun next time) and raises
    KeyboardInterrupt. Before it, the study's disk use is estimated (sweep/disk.py): refused
    when it will not fit the free space, unless ``force``; ``results_dir/<study>/disk.json``
    records it and the bytes per trial at the end.
    """
    if workers < 1:
        raise UserError(f"--workers {workers}: give 1 or more")
    spec = load_spec(spec_name)
    prof = _profile(spec, profile)
    validate_spec(spec.with_selection(None), prof)  # a refit spec: every option it may choose
    # the validation imported the training stack: fork the trial launchers now, while this
    # process has no threads and no database connections yet
    launchers = _fork_launchers(workers)
    spec, prof, name, url, st = _load(spec_name, storage, study, profile, hb=True)
    st_study = open_study(spec, st, name, prof)
    with study_lock(st, name):  # also serializes creating a fresh sqlite MLflow database
        c = _mlflow_client()
        parent = tracking.ensure_parent_run(
            c, st_study, spec.experiment, public_url(url), str(spec.path)
        )
    _check_disk(spec, st_study, c, parent, Path(runs_dir) / name, prof, force)
    threads = int(os.environ.get("OMP_NUM_THREADS") or max(1, (os.cpu_count() or 1) // workers))
    from tqdm import tqdm

    bar = tqdm(total=spec.n_trials, desc=name, unit="trial", disable=not progress, leave=True)
    ctx = SweepContext(
        spec=spec,
        study=st_study,
        storage_url=url,
        profile=prof,
        parent_run_id=parent,
        runs_dir=Path(runs_dir) / name,
        threads=threads,
        log=tqdm.write,
    )
    tqdm.write(
        f"study {name} on {public_url(url)}: {spec.n_trials} trials planned, {workers} worker(s); "
        f"MLflow parent run {parent} (experiment {spec.experiment})"
    )
    _stop_on_signals(ctx)
    t0 = time.time()
    pool = [Worker(ctx, i, launchers[i] if i < len(launchers) else None) for i in range(workers)]
    try:
        for i, w in enumerate(pool):
            w.start()
            if i + 1 < len(pool) and not ctx.stop.is_set():
                time.sleep(0.5)  # stagger the first claims a little
        while any(w.is_alive() for w in pool):
            for w in pool:
                w.join(timeout=1.0)
            _update(bar, st_study)
    except KeyboardInterrupt:  # a second Ctrl-C: do not wait (the trainings die with us)
        bar.close()
        raise
    interrupted = ctx.stop.is_set()
    _update(bar, st_study)
    bar.close()
    _close_lost_runs(st_study, c)
    errors = [w.error for w in pool if w.error is not None]
    states = Counter(t.state for t in st_study.get_trials(deepcopy=False))
    finished = not interrupted and not states[TrialState.RUNNING] and not states[TrialState.WAITING]
    files = render(st_study, spec, Path(results_dir), c, finished) if table else []
    sizes = disk.measure_trials(st_study, c, ctx.runs_dir)
    files.append(disk.write_disk_json(Path(results_dir), st_study, sizes, None))
    if interrupted:
        raise KeyboardInterrupt
    if errors:
        raise errors[0]
    return {
        "study": name,
        "wall_s": time.time() - t0,
        "states": {s.name: n for s, n in states.items()},
        "files": [str(f) for f in files],
        "parent_run_id": parent,
        "trials_run_here": sum(w.done for w in pool),
    }


def _check_disk(
    spec: SweepSpec,
    study: optuna.Study,
    c: Any,
    parent: str,
    runs_dir: Path,
    profile: str | None,
    force: bool,
) -> None:
    """Estimate the study's disk use and refuse it if it will not fit (``force``: go on);
    the first estimate of a study is kept in its user attrs for disk.json."""
    try:
        est = disk.estimate(spec, study, c, runs_dir, profile)
    except UserError as exc:
        if not force:
            raise
        print(f"warning: {exc} (--force: starting anyway)")
        return
    for where, why in est.detail.get("not_counted", {}).items():
        print(f"warning: study {study.study_name}: {where} not in the disk estimate ({why})")
    where = disk.check_fits(
        est, study.study_name, runs_dir, c.get_run(parent).info.artifact_uri, force
    )
    if disk.ESTIMATE_ATTR not in study.user_attrs:
        study.set_user_attr(
            disk.ESTIMATE_ATTR,
            {
                "rule": est.rule,
                "bytes_per_trial": est.per_trial,
                "cells_left": est.cells_left,
                "bytes": est.total,
                **est.detail,
                **where,
            },
        )


def _update(bar: Any, study: optuna.Study) -> None:
    states = Counter(t.state for t in study.get_trials(deepcopy=False))
    done = states[TrialState.COMPLETE] + states[TrialState.PRUNED]
    bar.n = min(done, bar.total)
    bar.set_postfix(
        running=states[TrialState.RUNNING], failed=states[TrialState.FAIL], refresh=False
    )
    bar.refresh()


def _load_existing(spec_name: str, storage: str | None, study: str | None, profile: str | None):
    spec, _prof, name, url, st = _load(spec_name, storage, study, profile, hb=False)
    try:
        s = optuna.load_study(study_name=name, storage=st)
    except KeyError:
        names = [x.study_name for x in optuna.get_all_study_summaries(st)]
        raise UserError(
            f"no study {name!r} in {public_url(url)} (studies there: {names}); "
            f"start it with: python -m vinet_lightning.sweep run {spec_name}"
        ) from None
    return spec, s


def status(
    spec_name: str, storage: str | None = None, study: str | None = None, profile: str | None = None
) -> str:
    """A few lines: trials per state, cells and their seeds, failures with reasons, running."""
    spec, s = _load_existing(spec_name, storage, study, profile)
    trials = s.get_trials(deepcopy=False)
    states = Counter(t.state.name for t in trials)
    lines = [
        f"study {s.study_name}: {spec.n_trials} planned; "
        + ", ".join(f"{n} {k.lower()}" for k, n in sorted(states.items()))
    ]
    if spec.is_grid:
        done = Counter(t.user_attrs.get("group") for t in trials if t.state == TrialState.COMPLETE)
        groups = list(dict.fromkeys(c.group for c in spec.cells()))
        full = sum(1 for g in groups if done[g] >= len(spec.seeds))
        lines.append(f"cells: {full}/{len(groups)} with all {len(spec.seeds)} seeds completed")
    try:
        b = s.best_trial
        lines.append(f"best: trial {b.number} {spec.metric}={b.value:.4f} {b.params}")
    except ValueError:
        pass  # nothing completed yet
    now = time.time()
    for t in trials:
        if t.state == TrialState.RUNNING:
            start = t.datetime_start.timestamp() if t.datetime_start else now
            lines.append(
                f"  running  trial {t.number} [{t.user_attrs.get('label', '')}] on "
                f"{t.user_attrs.get('worker', '?')} for {now - start:.0f} s"
            )
        elif t.state in (TrialState.FAIL, TrialState.PRUNED):
            reason = t.user_attrs.get("fail_reason") or "worker lost (no heartbeat): cell rerun"
            lines.append(
                f"  {t.state.name.lower():8s} trial {t.number} [{t.user_attrs.get('label', '')}]: "
                f"{reason}"
            )
    return "\n".join(lines)


def table(
    spec_name: str,
    storage: str | None = None,
    study: str | None = None,
    profile: str | None = None,
    results_dir: str | Path = "sweeps/results",
) -> list[Path]:
    """Render the study's tables and plots now (also while it runs)."""
    spec, s = _load_existing(spec_name, storage, study, profile)
    c = None
    try:
        c = tracking.client()
    except Exception:
        c = None
    states = Counter(t.state for t in s.get_trials(deepcopy=False))
    finished = not states[TrialState.RUNNING] and not states[TrialState.WAITING]
    return render(s, spec, Path(results_dir), c, finished and bool(states[TrialState.COMPLETE]))


def prune(
    spec_name: str,
    keep_top: int,
    storage: str | None = None,
    study: str | None = None,
    profile: str | None = None,
    results_dir: str | Path = "sweeps/results",
    runs_dir: str | Path = "runs/sweeps",
) -> PruneResult:
    """Delete the weights of every trial of the study but its ``keep_top`` best (sweep/prune.py);
    ``results_dir/<study>/disk.json`` gets the bytes per trial after it."""
    _spec, s = _load_existing(spec_name, storage, study, profile)
    c = _mlflow_client()
    before = disk.measure_trials(s, c, Path(runs_dir) / s.study_name)
    out = prune_study(s, c, keep_top)
    after = disk.measure_trials(s, c, Path(runs_dir) / s.study_name)
    disk.write_disk_json(Path(results_dir), s, before, after)
    return out
