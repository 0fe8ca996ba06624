"""Adaptive scheduling: a stream of terrain-class predictions → the active controller."""

from __future__ import annotations

import dataclasses
from collections import deque
from collections.abc import Sequence

from vinet_lightning.errors import ConfigError

__all__ = ["Scheduler", "SchedulerCounts", "SchedulerSettings"]


@dataclasses.dataclass
class SchedulerSettings:
    """Debouncing and fallback (defaults in conf/control/scheduler.yaml)."""

    window: int = 5
    """Votes kept: the last `window` valid predictions."""
    min_votes: int = 4
    """A class must win at least this many of the window's votes to become active (hysteresis:
    with window=1, min_votes=1 every prediction switches, i.e. no debouncing)."""
    min_dwell_s: float = 0.5
    """Minimum time between two switches."""
    timeout_s: float = 1.0
    """No valid prediction for this long → the fallback controller."""
    fallback: str | None = None
    """Controller used before the first decision, after a timeout, and for unknown classes;
    None: the first controller (p0, the catalog's first known terrain)."""

    def __post_init__(self) -> None:
        if self.window < 1 or not 1 <= self.min_votes <= self.window:
            raise ConfigError("window must be ≥ 1 and 1 ≤ min_votes ≤ window")
        if self.min_dwell_s < 0 or not self.timeout_s > 0:
            raise ConfigError("min_dwell_s must be ≥ 0 and timeout_s > 0")

    @classmethod
    def no_debounce(cls, fallback: str | None = None, timeout_s: float = 1.0) -> SchedulerSettings:
        """Switch on every prediction (the paper's behaviour, which chatters at transitions)."""
        return cls(window=1, min_votes=1, min_dwell_s=0.0, timeout_s=timeout_s, fallback=fallback)


@dataclasses.dataclass
class SchedulerCounts:
    """What happened to the stream."""

    predictions: int = 0
    switches: int = 0
    unknown: int = 0
    timeouts: int = 0


class Scheduler:
    """Chooses one of ``classes`` from predictions; ``update(t, pred)`` returns the active one."""

    def __init__(self, classes: Sequence[str], settings: SchedulerSettings | None = None) -> None:
        self.classes = list(classes)
        self.settings = settings or SchedulerSettings()
        if self.settings.fallback is None and self.classes:
            self.settings = dataclasses.replace(self.settings, fallback=self.classes[0])
        if self.settings.fallback not in self.classes:
            raise ConfigError(
                f"scheduler.fallback: {self.settings.fallback!r} is not one of the controllers "
                f"{', '.join(self.classes)}"
            )
        self.reset()

    def reset(self) -> None:
        """Start again on the fallback controller with empty votes and zero counts."""
        self.active = self.settings.fallback
        self.counts = SchedulerCounts()
        self._votes: deque[str] = deque(maxlen=self.settings.window)
        self._last_valid: float | None = None
        self._last_switch = -float("inf")
        self.history: list[tuple[float, str]] = []  # (t, controller) at each switch

    def update(self, t: float, prediction: str | None) -> str:
        """Feed one prediction (None: the classifier gave nothing this tick) at time t (s)."""
        s = self.settings
        if prediction is not None:
            self.counts.predictions += 1
            if prediction in self.classes:
                self._votes.append(prediction)
                self._last_valid = t
            else:
                self.counts.unknown += 1  # counted and ignored: it casts no vote
        if self._last_valid is not None and t - self._last_valid >= s.timeout_s:
            # predictions stopped (or only unknown ones arrive): fall back, forget stale votes
            self._votes.clear()
            self._last_valid = None
            self.counts.timeouts += 1
            self._switch(t, s.fallback)
            return self.active
        if self._votes:
            best = max(self.classes, key=lambda c: self._votes.count(c))
            if (
                best != self.active
                and self._votes.count(best) >= s.min_votes
                and t - self._last_switch >= s.min_dwell_s
            ):
                self._switch(t, best)
        return self.active

    def _switch(self, t: float, to: str) -> None:
        if to == self.active:
            return
        self.active = to
        self._last_switch = t
        self.counts.switches += 1
        self.history.append((t, to))
