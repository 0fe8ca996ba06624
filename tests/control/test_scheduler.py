"""Scheduler: debouncing at chattering transitions, unknown classes, timeouts and the fallback."""

from __future__ import annotations

import numpy as np
import pytest

from vinet_lightning.control.scheduler import Scheduler, SchedulerSettings
from vinet_lightning.errors import ConfigError

CLASSES = ["black_carpet", "concrete", "grass", "soil", "mulch"]


def _chattering_stream(seed: int = 0) -> list[tuple[float, str]]:
    """10 Hz predictions: mulch → soil → black_carpet, alternating near each transition."""
    rng = np.random.default_rng(seed)
    out = []
    for k in range(300):
        t = 0.1 * k
        true = "mulch" if t < 10 else ("soil" if t < 20 else "black_carpet")
        prev = "mulch" if t < 15 else "soil"
        near = min(abs(t - 10), abs(t - 20)) < 1.0
        pred = prev if near and rng.random() < 0.5 else true
        if rng.random() < 0.05:  # isolated misclassifications anywhere
            pred = str(rng.choice(CLASSES))
        out.append((t, pred))
    return out


def _run(settings: SchedulerSettings, stream) -> Scheduler:
    sch = Scheduler(CLASSES, settings)
    for t, p in stream:
        sch.update(t, p)
    return sch


def test_debouncing_removes_chattering():
    stream = _chattering_stream()
    raw = _run(SchedulerSettings.no_debounce(fallback="mulch"), stream)
    deb = _run(SchedulerSettings(window=5, min_votes=4, min_dwell_s=0.5, fallback="mulch"), stream)
    # two true transitions: the debounced scheduler switches exactly twice, the raw one chatters
    assert deb.counts.switches == 2
    assert [c for _, c in deb.history] == ["soil", "black_carpet"]
    assert raw.counts.switches > 10
    # and it commits soon after each transition (within the chattering window + a few votes)
    assert 10.0 <= deb.history[0][0] <= 11.5 and 20.0 <= deb.history[1][0] <= 21.5


def test_min_dwell_limits_the_switch_rate():
    alternating = [(0.1 * k, CLASSES[k % 2]) for k in range(100)]
    sch = _run(SchedulerSettings(window=1, min_votes=1, min_dwell_s=1.0), alternating)
    times = [t for t, _ in sch.history]
    assert np.all(np.diff(times) >= 1.0 - 1e-9)
    assert sch.counts.switches <= 11


def test_unknown_classes_and_silence_fall_back():
    sch = Scheduler(
        CLASSES, SchedulerSettings(window=3, min_votes=2, timeout_s=1.0, fallback="black_carpet")
    )
    assert sch.active == "black_carpet"  # before any decision
    for k in range(5):
        sch.update(0.1 * k, "mulch")
    assert sch.active == "mulch"
    for k in range(5, 30):  # the classifier now only says something the controllers don't know
        sch.update(0.1 * k, "lava")
    assert sch.counts.unknown == 25
    assert sch.active == "black_carpet" and sch.counts.timeouts == 1
    sch.update(3.1, "soil")
    assert sch.active == "black_carpet"  # one vote is not enough
    sch.update(3.2, "soil")
    assert sch.active == "soil"
    for k in range(33, 60):  # predictions stop entirely
        sch.update(0.1 * k, None)
    assert sch.active == "black_carpet" and sch.counts.timeouts == 2
    assert sch.counts.switches == 4


def test_bad_settings_are_config_errors():
    with pytest.raises(ConfigError, match="min_votes"):
        SchedulerSettings(window=2, min_votes=3)
    with pytest.raises(ConfigError, match="fallback: 'lava' is not one of the controllers"):
        Scheduler(CLASSES, SchedulerSettings(fallback="lava"))


def test_a_null_fallback_is_the_first_controller_of_the_catalog():
    from vinet_lightning.control.settings import load_scheduler_settings

    classes = ["m_black_carpet", "m_concrete", "m_grass"]
    s = Scheduler(classes, load_scheduler_settings())
    assert s.active == "m_black_carpet"
    assert s.settings.fallback == "m_black_carpet"
