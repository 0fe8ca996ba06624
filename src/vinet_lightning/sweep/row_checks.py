"""What each sweep trial ran with, and the table's refusal of a row whose seeds disagree on it.

A worker records ``trial_settings`` as the trial's ``settings`` user attribute: the command, its
CLI settings without the seed and the per-trial bookkeeping (run folder, MLflow run), the sha256
of every ``--config`` file, and the commit it ran at. ``check_rows`` refuses a table row (a cell:
its seeds) whose completed trials differ in any of it but the seed and the commit (one clear
error naming the row and the setting); ``write_provenance`` writes the table's
``provenance.json`` (every trial's commit and settings, with ``vinet_lightning.provenance``).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import optuna
from optuna.trial import TrialState

from vinet_lightning.hashing import sha256_file
from vinet_lightning.provenance import git_state, require_same_settings, write_result
from vinet_lightning.sweep.spec import SEED_KEY, SPLIT_SEED_KEY, SweepSpec

__all__ = ["check_rows", "trial_settings", "write_provenance"]

SETTINGS_ATTR = "settings"
_VARY = ("seed", "commit", "dirty")  # what the seeds of one row may differ in


def trial_settings(
    command: str, args: Sequence[str], seed: int | None, managed: Mapping[str, Any]
) -> dict[str, Any]:
    """The settings of one trial from its CLI ``args`` (``--config F`` / ``--key value``)."""
    configs: dict[str, str] = {}
    settings: dict[str, str] = {}
    skip = {f"--{k}" for k in (*managed, SEED_KEY, SPLIT_SEED_KEY)}
    it = iter(args)
    for flag in it:
        value = next(it, "")
        if flag == "--config":
            p = Path(value)
            configs[value] = sha256_file(p) if p.is_file() else "missing"
        elif flag not in skip:
            settings[flag[2:]] = value
    g = git_state()
    return {
        "command": command,
        "configs": configs,
        "cli": settings,
        "seed": seed,
        "commit": g["commit"],
        "dirty": g["dirty"],
    }


def _groups(study: optuna.Study) -> dict[str, list[optuna.trial.FrozenTrial]]:
    out: dict[str, list] = {}
    for t in study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,)):
        if t.user_attrs.get("group") is not None:
            out.setdefault(str(t.user_attrs["group"]), []).append(t)
    return out


def check_rows(study: optuna.Study, spec: SweepSpec) -> None:
    """Refuse (UserError) a row whose completed seeds ran with different settings; trials from
    before settings were recorded count as ``(absent)``, so a row mixing them is refused too,
    and a row with none recorded is not checked."""
    for group, trials in _groups(study).items():
        recorded = {f"trial {t.number}": t.user_attrs.get(SETTINGS_ATTR) or {} for t in trials}
        if len(recorded) > 1 and any(recorded.values()):
            # only the top-level seed/commit/dirty may differ: a CLI setting whose name ends in
            # ``.seed`` (``cli.<flag>``) is a setting like any other
            shared = {
                n: {k: v for k, v in s.items() if k not in _VARY} for n, s in recorded.items()
            }
            require_same_settings(f"{study.study_name}: {group}", shared)


def _data_fingerprints(trials: Sequence[optuna.trial.FrozenTrial]) -> dict[int, str]:
    """Each trial's dataset fingerprint, from the ``data_fingerprint`` tag its training wrote
    on its MLflow run (``not recorded`` where the run or the tag is not there)."""
    ids = {t.number: t.user_attrs.get("mlflow_run_id") for t in trials}
    found: dict[int, str] = {n: "not recorded" for n in ids}
    if not any(ids.values()):
        return found
    import mlflow

    from vinet_lightning.sweep.tracking import client

    c = client()
    for n, run_id in ids.items():
        if not run_id:
            continue
        try:
            found[n] = str(c.get_run(run_id).data.tags.get("data_fingerprint", "not recorded"))
        except mlflow.exceptions.MlflowException:
            found[n] = "not recorded (run not in the tracking store)"
    return found


def write_provenance(study: optuna.Study, spec: SweepSpec, out_dir: Path) -> Path:
    """``out_dir/provenance.json``: the spec, and per completed trial its seed, commit, settings
    and dataset fingerprint; the file's ``data`` names the spec's and the datasets' fingerprints."""
    done = [t for ts in _groups(study).values() for t in ts]
    data = _data_fingerprints(done)
    trials = {
        str(t.number): {
            "group": t.user_attrs.get("group"),
            "label": t.user_attrs.get("label"),
            **(t.user_attrs.get(SETTINGS_ATTR) or {"settings": "not recorded"}),
            "data_fingerprint": data[t.number],
        }
        for t in done
    }
    body = {
        "study": study.study_name,
        "spec": str(spec.path),
        "spec_fingerprint": study.user_attrs.get("spec_fingerprint"),
        "trials": trials,
    }
    return write_result(
        Path(out_dir) / "provenance.json",
        body,
        args={"spec": str(spec.path), "study": study.study_name},
        data={
            "spec": str(study.user_attrs.get("spec_fingerprint")),
            "datasets": ",".join(sorted(set(data.values()))) or "none",
        },
    )
