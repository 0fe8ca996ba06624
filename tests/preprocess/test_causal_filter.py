"""The causal anti-aliasing filter: chunk-invariant (the robot's incremental filtering equals the
cache's), causal (the future never changes the past), the default, and zero_phase kept."""

from __future__ import annotations

import numpy as np
import pytest

from vinet_lightning.errors import ConfigError
from vinet_lightning.preprocess.resample import DT_INTERVALS, CausalImuStream, ImuResampler
from vinet_lightning.preprocess.settings import load_prep_config, prep_config_from_resolved


def _imu(n=3000, seed=0, gap_at=1500):
    rng = np.random.default_rng(seed)
    t = 100.0 + np.cumsum(rng.uniform(0.004, 0.006, n))  # 200 Hz with jitter
    t[gap_at:] += 0.4  # one gap longer than max_gap_s
    return t, rng.normal(size=(n, 6))


def test_incremental_filtering_is_bit_identical_to_one_batch():
    t, v = _imu()
    whole = CausalImuStream(30.0, 0.1)
    whole.push(t, v)
    whole.close()
    rng = np.random.default_rng(1)
    parts = CausalImuStream(30.0, 0.1)
    i = 0
    while i < len(t):
        k = int(rng.integers(1, 9))
        parts.push(t[i : i + k], v[i : i + k])
        i += k
    parts.close()
    assert whole.n_gaps == parts.n_gaps == 1
    assert len(whole.finished) == len(parts.finished) == 2
    for a, b in zip(whole.finished, parts.finished):
        assert (a.t0, a.dt) == (b.t0, b.dt)
        assert np.array_equal(a.values, b.values)  # bit for bit, not approximately


def test_the_resampler_is_the_stream_and_it_is_causal():
    t, v = _imu(gap_at=10**9)
    res = ImuResampler(t, v, 30.0, 0.1)  # causal is the default
    times = 101.0 + np.arange(60)[None, :] / 30.0
    w, ok = res.sample(times)
    assert ok.all() and np.isfinite(w).all()
    # changing what comes after the window changes nothing in it (zero_phase: it does)
    v2 = v.copy()
    v2[t > times[0, -1] + 0.02] += 5.0
    w2, _ = ImuResampler(t, v2, 30.0, 0.1).sample(times)
    assert np.array_equal(w, w2)
    z, _ = ImuResampler(t, v, 30.0, 0.1, imu_filter="zero_phase").sample(times)
    z2, _ = ImuResampler(t, v2, 30.0, 0.1, imu_filter="zero_phase").sample(times)
    assert np.abs(z - z2).max() > 1e-3
    # the filter low-passes: the filtered grid's variance is well below the white input's
    assert res.segments[0].values.std() < 0.6 * v.std()


def test_period_from_the_first_intervals_and_short_stretches():
    t = 5.0 + np.arange(DT_INTERVALS) * 0.005  # fewer samples than the period needs
    res = ImuResampler(t, np.zeros((len(t), 6)), 30.0, 0.1)
    assert res.segments == []
    s = CausalImuStream(30.0, 0.1)
    s.push(t, np.zeros((len(t), 6)))
    assert not s.ready
    s.push(np.array([t[-1] + 0.005]), np.zeros((1, 6)))
    assert s.ready and s.dt == pytest.approx(0.005) and s.n >= DT_INTERVALS


def test_setting_default_and_old_settings():
    assert load_prep_config().imu_filter == "causal"
    with pytest.raises(ConfigError, match="imu_filter: 'acausal'"):
        load_prep_config(imu_filter="acausal")
    d = load_prep_config().resolved()
    assert d["imu_filter"] == "causal"
    assert prep_config_from_resolved(d).imu_filter == "causal"
    d.pop("imu_filter")  # settings saved before the causal filter existed
    assert prep_config_from_resolved(d).imu_filter == "zero_phase"
    assert (
        load_prep_config().fingerprint() != load_prep_config(imu_filter="zero_phase").fingerprint()
    )
