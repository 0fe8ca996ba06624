"""What ``nav navigate`` reports beyond the tracking table: per mode, the classifier's predictions
pooled over runs (agreement, frames without a sample, inference time, the predicted controllers
per terrain under the patch), and one JSON row per run."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from vinet_lightning.nav.course import CourseResult, RunRecord

__all__ = ["classifier_lines", "run_rows"]


def _pooled(counts: list[Mapping[str, int]]) -> dict[str, int]:
    out: dict[str, int] = {}
    for c in counts:
        for k, v in c.items():
            out[k] = out.get(k, 0) + v
    return out


def _by_terrain(cl: list[dict[str, Any]]) -> dict[str, dict[str, int]]:
    """Terrain under the patch -> predicted controller -> predictions, over every run."""
    by: dict[str, dict[str, int]] = {}
    for c in cl:
        for ter, counts in c.get("by_terrain", {}).items():
            for k, v in counts.items():
                by.setdefault(ter, {})[k] = by.setdefault(ter, {}).get(k, 0) + v
    return by


def _mode_lines(
    mode: str, runs: list[RunRecord], labels: Mapping[str, str], source: str | None
) -> list[str]:
    cl = [r.classifier for r in runs if r.classifier]
    if not cl:
        return []
    n = sum(c["predictions"] for c in cl)
    if "latency" in cl[0]:  # the runtime's own summary
        return [f"{mode}: {n} predictions ({n / len(cl):.0f} per run) from {source}"]
    skipped = _pooled([c["skipped"] for c in cl])
    agree = np.mean([c["agreement"] for c in cl if "agreement" in c])
    ms = np.median([c["infer_ms_median"] for c in cl if c["infer_ms_median"]])
    out = [
        f"{mode}: {n} predictions ({n / len(cl):.0f} per run), agreement with the "
        f"label of the terrain at the patch centre {agree:.3f}; frames without a "
        f"sample: {skipped or 'none'}; inference median {ms:.1f} ms ({source})"
    ]
    for ter, counts in _by_terrain(cl).items():
        tot = sum(counts.values())
        want = labels.get(ter, ter)
        ranked = sorted(counts.items(), key=lambda kv: -kv[1])
        top = ", ".join(f"{k} {v / tot:.2f}" for k, v in ranked)
        out.append(f"  patch on {ter:<17} (label {want:<12}) {tot:>5} predictions: {top}")
    return out


def classifier_lines(
    result: CourseResult,
    labels: Mapping[str, str],
    checkpoint: str | None = None,
    bundle: str | None = None,
) -> list[str]:
    """Per mode with a classifier (VINet's predictor, the runtime's loop): its pooled summary.
    ``checkpoint``/``bundle`` name where VINet's and the runtime's predictions came from."""
    out: list[str] = []
    for mode, runs in result.by_mode().items():
        cl = [r.classifier for r in runs if r.classifier]
        source = bundle if cl and "latency" in cl[0] else checkpoint
        out += _mode_lines(mode, runs, labels, source)
    return out


def run_rows(result: CourseResult) -> list[dict[str, Any]]:
    """One JSON row per run: mode, reference, seed, errors, switches, faults (and classifier)."""
    return [
        {
            "mode": r.mode,
            "reference": r.reference,
            "seed": r.seed,
            **r.error.as_dict(),
            "switches": r.switches,
            "ideal_switches": r.ideal_switches,
            "faults": r.faults,
            "fault_kinds": r.fault_kinds,
            "unknown_predictions": r.unknown,
            **({"classifier": r.classifier} if r.classifier else {}),
        }
        for r in result.runs
    ]
