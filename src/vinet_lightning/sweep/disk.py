"""A study's disk use: the estimate ``sweep run`` makes before any trial, its refusal, and
``sweeps/results/<study>/disk.json`` (bytes per trial, run folder plus MLflow artifacts).

The estimate is measured where it can be: the mean bytes of this study's finished trials (run
folder plus the run's artifacts) × the cells left. With none finished it is the parameter rule:
the largest cell's parameter count × 4 B × 1.1 (its weights-only checkpoint, float32) plus
:data:`FIGURES_BYTES` (a trial's figures, configs and logs), × the cells left. The parameter count
comes from the spec's model config without training: each cell's ``model.net`` parsed by the
training CLI, the fields that are the data's (classes, IMU channels, window, patch size) read
from its datamodule, and the network built on torch's ``meta`` device (no memory, no weights read).
"""

from __future__ import annotations

import dataclasses
import importlib
import json
import shutil
from collections.abc import Callable
from pathlib import Path
from typing import Any
from urllib.parse import unquote, urlparse

import optuna
import torch
from optuna.trial import TrialState

from vinet_lightning.config import from_dict
from vinet_lightning.errors import UserError
from vinet_lightning.lit.checks import data_geometry
from vinet_lightning.models.config import VINetConfig
from vinet_lightning.models.vinet import VINet
from vinet_lightning.provenance import write_result
from vinet_lightning.sweep.spec import SweepSpec
from vinet_lightning.sweep.validate import parse_trial_lines

__all__ = [
    "ESTIMATE_ATTR",
    "FIGURES_BYTES",
    "DiskEstimate",
    "check_fits",
    "estimate",
    "measure_trials",
    "parameter_count",
    "write_disk_json",
]

#: a finished trial's bytes besides its checkpoint (figures, configs, logs, test results: run
#: folder plus MLflow artifacts), measured on ``make sweep SWEEP=smoke STUDY=smoke_disk`` (its
#: trials log no checkpoint): 82.5-82.7 kB of run folder plus 82.1-82.4 kB of MLflow artifacts
#: per trial, 76.9 kB of figures in each (sweeps/results/smoke_disk/disk.json); rounded up
FIGURES_BYTES = 170_000
#: the study's user attr holding the estimate made before it started (``DiskEstimate``)
ESTIMATE_ATTR = "disk_estimate"
WEIGHT_BYTES = 4  # float32
OVERHEAD = 1.1  # checkpoint keys and metadata beside the tensors


@dataclasses.dataclass(frozen=True)
class DiskEstimate:
    """Bytes a study still needs: ``per_trial`` × ``cells_left``, by ``rule``."""

    rule: str  # "measured" (finished trials of this study) or "parameters"
    per_trial: int
    cells_left: int
    detail: dict[str, Any]

    @property
    def total(self) -> int:
        return self.per_trial * self.cells_left


def _folder_bytes(path: Path) -> int:
    return sum(f.stat().st_size for f in path.rglob("*") if f.is_file()) if path.is_dir() else 0


def _artifact_bytes(client: Any, run_id: str, path: str | None = None) -> int:
    """Bytes of a run's artifacts, listed through MLflow (a tracking server's store too)."""
    total = 0
    for a in client.list_artifacts(run_id, path):
        total += _artifact_bytes(client, run_id, a.path) if a.is_dir else int(a.file_size or 0)
    return total


def measure_trials(study: optuna.Study, client: Any, runs_dir: Path) -> dict[str, dict[str, int]]:
    """trial number -> ``run_folder`` and ``artifacts`` bytes of every finished trial."""
    out = {}
    for t in study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,)):
        run_id = t.user_attrs.get("mlflow_run_id")
        art = _artifact_bytes(client, run_id) if run_id else 0
        folder = _folder_bytes(Path(runs_dir) / f"trial_{t.number:04d}")
        out[str(t.number)] = {"run_folder": folder, "artifacts": art}
    return out


def _datamodule(data: Any) -> Any:
    """The parsed ``data`` (class_path, init_args) instantiated, not set up."""
    module, _, name = str(data["class_path"]).rpartition(".")
    cls = getattr(importlib.import_module(module), name)
    init = data.get("init_args") or {}
    return cls(**{k: (v.as_dict() if hasattr(v, "as_dict") else v) for k, v in init.items()})


def parameter_count(net: VINetConfig, data: Any | None) -> int:
    """Parameters of the network ``net`` builds, the data's fields taken from ``data`` (the
    parsed datamodule), built on the meta device (pretrained weights are not read)."""
    if net.derived:
        dm = _datamodule(data)
        geometry = data_geometry(dm)
        if net.num_classes is None and "num_classes" not in geometry:
            dm.setup("fit")  # a datamodule that knows its classes only once set up
            geometry = data_geometry(dm)
        net = net.resolved(**geometry)
    with torch.device("meta"):
        model = VINet(dataclasses.replace(net, pretrained="off"))
    return sum(p.numel() for p in model.parameters())


def _cell_parameters(spec: SweepSpec, profile: str | None) -> tuple[int, dict[str, str]]:
    """The largest parameter count over the spec's distinct trial command lines, and the lines
    that could not be counted (where -> why: a cell whose network cannot be built fails in its
    training, before it writes weights). ValueError when none could be counted."""
    counts, failed = [], {}
    for where, ns in parse_trial_lines(spec, profile):
        try:
            net = from_dict(VINetConfig, ns["model"]["net"].as_dict(), "model.net")
            counts.append(parameter_count(net, ns.get("data")))
        except Exception as exc:  # any config the count cannot read
            failed[where] = (str(exc).splitlines() or [type(exc).__name__])[0]
    if not counts:
        raise ValueError(next(iter(failed.values()), "no trial command line"))
    return max(counts), failed


def estimate(
    spec: SweepSpec,
    study: optuna.Study,
    client: Any,
    runs_dir: Path,
    profile: str | None,
) -> DiskEstimate:
    """The study's disk use still to come (see the module's docstring). UserError, naming the
    study, when it cannot be made."""
    trials = study.get_trials(deepcopy=False)
    left = max(0, spec.n_trials - sum(t.state == TrialState.COMPLETE for t in trials))
    measured = measure_trials(study, client, runs_dir)
    if measured:
        sizes = [m["run_folder"] + m["artifacts"] for m in measured.values()]
        per = round(sum(sizes) / len(sizes))
        return DiskEstimate("measured", per, left, {"finished_trials": len(sizes)})
    try:
        n, failed = _cell_parameters(spec, profile)
    except Exception as exc:  # any config the count cannot read: the user decides (--force)
        raise UserError(
            f"study {study.study_name!r}: its disk use cannot be estimated (no finished trial, "
            f"and the parameter count of {spec.path} failed: {str(exc).splitlines()[0]}); "
            "run it with --force to start without the estimate"
        ) from None
    per = int(n * WEIGHT_BYTES * OVERHEAD) + FIGURES_BYTES
    detail = {"parameters": n, "figures_bytes": FIGURES_BYTES}
    if failed:
        detail["not_counted"] = failed
    return DiskEstimate("parameters", per, left, detail)


def _local_root(artifact_uri: str) -> Path | None:
    u = urlparse(artifact_uri)
    return Path(unquote(u.path)) if u.scheme in ("file", "") else None


def _existing(path: Path) -> Path:
    path = Path(path).resolve()
    while not path.exists():
        path = path.parent
    return path


def _shown(path: Path) -> str:
    """``path`` relative to the working directory when under it (a result file names no
    machine's folders)."""
    try:
        return str(path.relative_to(Path.cwd().resolve())) or "."
    except ValueError:
        return str(path)


def check_fits(
    est: DiskEstimate,
    study_name: str,
    runs_dir: Path,
    artifact_uri: str,
    force: bool,
    say: Callable[[str], None] = print,
) -> dict[str, Any]:
    """Print the estimate and the free space of the run root and the (local) artifact root;
    UserError when the estimate exceeds the smaller of them, unless ``force``."""
    roots = {"run root": _existing(runs_dir)}
    art = _local_root(artifact_uri)
    if art is not None:
        roots["artifact root"] = _existing(art)
    free = {name: shutil.disk_usage(p).free for name, p in roots.items()}
    shown = "; ".join(f"{n} {_shown(roots[n])}: {f / 1e9:.2f} GB free" for n, f in free.items())
    line = (
        f"study {study_name}: disk estimate {est.total / 1e6:.1f} MB ({est.cells_left} cells × "
        f"{est.per_trial / 1e6:.2f} MB, {est.rule} rule); {shown}"
    )
    say(line)
    if est.total > min(free.values()) and not force:
        raise UserError(f"{line}: it does not fit; free space first, or run with --force")
    return {"free_bytes": free, "roots": {n: _shown(p) for n, p in roots.items()}}


def _mean(sizes: dict[str, dict[str, int]]) -> float | None:
    totals = [m["run_folder"] + m["artifacts"] for m in sizes.values()]
    return sum(totals) / len(totals) if totals else None


def write_disk_json(
    out_dir: Path,
    study: optuna.Study,
    before: dict[str, dict[str, int]],
    after: dict[str, dict[str, int]] | None,
) -> Path:
    """``out_dir/<study>/disk.json``: bytes per trial before (and after) prune, the estimate made
    before the study (its user attr), with provenance; a prune keeps the file's ``before``."""
    path = Path(out_dir) / study.study_name / "disk.json"
    if after is not None and path.is_file():
        before = json.loads(path.read_text(encoding="utf-8")).get("before_prune") or before
    body = {
        "study": study.study_name,
        "estimate": study.user_attrs.get(ESTIMATE_ATTR),
        "before_prune": before,
        "after_prune": after,
        "bytes_per_trial": {
            "before_prune": _mean(before),
            "after_prune": None if after is None else _mean(after),
        },
    }
    return write_result(path, body)
