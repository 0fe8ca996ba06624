"""The parity samples of a bundle: real inputs of the model, made from logs by the preprocessing
its description names (:func:`vinet_lightning.preprocess.samples.process_log`), never by
rebuilding the training's datamodule.

The logs are ``--data LOGS``, else the training run's own ``data.init_args.sources`` (read from
its resolved config: the registered version's, ``--config``, or its MLflow run's). The samples
are spread over the first logs (round robin), as the robot gets them: uint8 patches (B,3,P,P)
and IMU windows in physical units (B,D,C).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import yaml

from vinet_lightning.artifacts.model import ModelDescription
from vinet_lightning.errors import LogError, UserError
from vinet_lightning.logs.reader import find_logs
from vinet_lightning.preprocess.samples import process_log
from vinet_lightning.preprocess.settings import prep_config_from_resolved

__all__ = ["PARITY_SAMPLES", "parity_samples", "run_config", "run_sources"]

#: parity samples: the fewest that check batch 8 and (its first) batch 1
PARITY_SAMPLES = 8


def run_config(
    configs: list[Path], run_id: str | None, tracking_uri: str | None, tmp: Path, notes: list[str]
) -> dict | None:
    """The training run's resolved config (fit's): the first of ``configs`` with a ``data``
    section, else the one of its MLflow run ``run_id`` (downloaded into ``tmp``)."""
    paths = list(configs)
    if not paths and run_id:
        try:
            from vinet_lightning.registry.store import open_store

            store = open_store(tracking_uri)
            names = [a.path for a in store.client.list_artifacts(run_id) if not a.is_dir]
            for n in sorted(x for x in names if x.startswith("config") and x.endswith(".yaml")):
                paths.append(Path(store.client.download_artifacts(run_id, n, str(tmp))))
        except Exception as exc:  # no store / no such run: the user can pass --config / --data
            notes.append(f"run {run_id}: config not found ({type(exc).__name__})")
    fit = [p for p in paths if "fit" in p.name] or paths
    for p in fit:
        doc = yaml.safe_load(Path(p).read_text("utf-8")) or {}
        if isinstance(doc.get("data"), dict):
            return doc
    return None


def run_sources(cfg: dict | None) -> list[str]:
    """The logs the run trained on (its config's ``data.init_args.sources``), or []."""
    init = ((cfg or {}).get("data") or {}).get("init_args") or {}
    sources = init.get("sources") or []
    return [str(sources)] if isinstance(sources, (str, Path)) else [str(s) for s in sources]


def parity_samples(
    model: ModelDescription, sources: list[str], n: int = PARITY_SAMPLES
) -> tuple[np.ndarray, np.ndarray, str]:
    """Up to ``n`` samples of the logs of ``sources`` as raw model inputs (uint8 patches and
    IMU windows in physical units), and where they came from; one UserError when there are none
    or they do not fit the model."""
    if not sources:
        raise UserError(
            "the parity check needs real samples: no training config found (neither in the "
            "registered version nor its MLflow run); pass --data LOGS (the run's logs), or "
            "--config the run's config_fit.yaml"
        )
    try:
        logs = find_logs(sources)
    except LogError as exc:
        raise UserError(f"parity samples: {exc} (pass --data LOGS of the run's data)") from None
    cfg = prep_config_from_resolved(model.preprocessing, "the model's preprocessing")
    per_log: list[tuple[Any, np.ndarray]] = []
    for path in logs[:n]:  # n logs at most: each gives at least one sample
        try:
            s = process_log(path, cfg)
        except LogError as exc:
            raise UserError(f"parity samples: {exc}") from None
        if len(s.index):
            per_log.append((s, np.linspace(0, len(s.index) - 1, min(n, len(s.index))).astype(int)))
    picks = [(s, int(rows[k])) for k in range(n) for s, rows in per_log if k < len(rows)][
        :n
    ]  # round robin over the logs
    if not picks:
        raise UserError(
            f"parity samples: the model's preprocessing makes no sample of {len(logs[:n])} "
            f"log(s) of {', '.join(sources)} (no terrain label, or too short); pass --data LOGS "
            "of the run's data"
        )
    p = model.patch_px
    image = np.zeros((len(picks), 3, p, p), dtype=np.uint8)
    imu = np.stack([s.imu[i] for s, i in picks]).astype(np.float32)
    for j, (s, i) in enumerate(picks):
        row = int(s.index["img"][i])
        if row >= 0:  # an IMU-only sample has no patch: zeros (the model's image input)
            image[j] = s.images[row]
    if imu.shape[1:] != (model.window, model.imu_channels):
        raise UserError(
            f"parity samples: the logs give IMU windows of {imu.shape[1]} x {imu.shape[2]}, "
            f"the model takes {model.window} x {model.imu_channels}; pass --data LOGS recorded "
            "with the model's topics"
        )
    where = f"{len(picks)} samples of {len(per_log)} log(s) of {', '.join(sources)}"
    return np.ascontiguousarray(image), np.ascontiguousarray(imu), where
