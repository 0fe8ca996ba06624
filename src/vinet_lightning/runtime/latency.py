"""Per-stage timings of the control step and their table (p50, p99, max, share of the step)."""

from __future__ import annotations

import time
from collections import defaultdict

import numpy as np

__all__ = ["STAGES", "Latency"]

#: the stages of one control step, in order (``step`` is the whole step)
STAGES = ("ingest", "patch", "imu_window", "perception", "scheduler", "nmpc", "gp", "output")


class Latency:
    """``with lat.stage("nmpc"): ...`` inside ``with lat.step(): ...``; :meth:`table` at the end."""

    def __init__(self) -> None:
        self.samples: dict[str, list[float]] = defaultdict(list)
        self._t0: float | None = None

    def add(self, stage: str, seconds: float) -> None:
        """Record one timing (seconds)."""
        self.samples[stage].append(seconds)

    def start(self) -> float:
        """Now (perf_counter)."""
        return time.perf_counter()

    def since(self, stage: str, t0: float) -> float:
        """Record ``now - t0`` under ``stage``; returns now."""
        now = time.perf_counter()
        self.samples[stage].append(now - t0)
        return now

    def summary(self) -> dict[str, dict[str, float]]:
        """stage -> {n, p50_ms, p99_ms, max_ms, share}; share: of the summed ``step`` time
        (``step_frame``, the steps that ran perception, is a subset of ``step``: share 1)."""
        total = float(np.sum(self.samples.get("step", [0.0]))) or 1.0
        out = {}
        for st in (*STAGES, "step", "step_frame"):
            x = np.asarray(self.samples.get(st, []), dtype=float)
            if not len(x):
                continue
            out[st] = {
                "n": len(x),
                "p50_ms": float(np.percentile(x, 50) * 1e3),
                "p99_ms": float(np.percentile(x, 99) * 1e3),
                "max_ms": float(x.max() * 1e3),
                "share": 1.0 if st == "step_frame" else float(x.sum() / total),
            }
        return out

    def table(self) -> str:
        """The summary as a text table."""
        rows = [f"{'stage':<11} {'n':>6} {'p50 ms':>8} {'p99 ms':>8} {'max ms':>8} {'share':>6}"]
        for st, s in self.summary().items():
            rows.append(
                f"{st:<11} {s['n']:>6} {s['p50_ms']:>8.3f} {s['p99_ms']:>8.3f} "
                f"{s['max_ms']:>8.3f} {s['share'] * 100:>5.1f}%"
            )
        return "\n".join(rows)
