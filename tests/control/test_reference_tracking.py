"""References at the robot's scale and the paper's tracking-error decomposition."""

from __future__ import annotations

import numpy as np
import pytest

from vinet_lightning.control.reference import SHAPES, ReferenceSpec, make_reference
from vinet_lightning.control.settings import load_nmpc_settings, load_reference_specs
from vinet_lightning.control.tracking import pool, tracking_error


@pytest.mark.parametrize("shape", SHAPES)
def test_shapes_start_and_end_at_rest_and_are_consistent(shape):
    ref = make_reference(ReferenceSpec(shape))
    assert ref.v[0] == pytest.approx(0.0, abs=1e-2) and ref.v[-1] == pytest.approx(0.0, abs=1e-2)
    assert ref.v.max() == pytest.approx(0.3, abs=1e-3)
    # integrating the feed-forward [v, ω] along the unicycle reproduces the path
    th = ref.theta[0] + np.concatenate([[0], np.cumsum(ref.w[:-1] * np.diff(ref.t))])
    x = np.concatenate([[0], np.cumsum(ref.v[:-1] * np.cos(th[:-1]) * np.diff(ref.t))])
    assert np.abs(x - ref.x).max() < 0.03
    assert np.abs(th - ref.theta).max() < 0.05


def test_configured_references_are_feasible_for_every_terrain():
    specs = load_reference_specs()
    assert len(specs) >= 5
    for terrain in ("black_carpet", "concrete", "grass", "soil", "mulch"):
        s = load_nmpc_settings(terrain)
        for name, spec in specs.items():
            make_reference(spec, name).check_feasible(
                np.array(s.u_min), np.array(s.u_max), np.array(s.du_max)
            )


def test_lateral_and_longitudinal_errors_in_the_path_frame():
    ref = make_reference(ReferenceSpec("circle", radius=1.0))
    t = np.linspace(0.0, ref.duration, 400)
    r = ref.states(t)
    normal = np.stack([-np.sin(r[:, 2]), np.cos(r[:, 2])], 1)
    tangent = np.stack([np.cos(r[:, 2]), np.sin(r[:, 2])], 1)
    lat = tracking_error(t, r[:, :2] + 0.05 * normal, ref)
    assert lat.lateral == pytest.approx(0.05) and lat.longitudinal == pytest.approx(0.0, abs=1e-9)
    lon = tracking_error(t, r[:, :2] - 0.03 * tangent + 0.04 * normal, ref)
    assert lon.longitudinal == pytest.approx(0.03) and lon.lateral == pytest.approx(0.04)
    assert lon.overall == pytest.approx(0.05)  # overall² = longitudinal² + lateral²
    both = pool([lat, lon])
    assert both.runs == 2 and both.samples == 800
    assert both.lateral == pytest.approx(np.sqrt((0.05**2 + 0.04**2) / 2))
    # a lost pose (NaN) is left out, not propagated
    xy = r[:, :2].copy()
    xy[10] = np.nan
    assert tracking_error(t, xy, ref).samples == 399


def test_transformed_reference_moves_the_start():
    ref = make_reference(ReferenceSpec("lane_change")).transformed(1.0, 2.0, np.pi / 2)
    assert ref.start_pose() == pytest.approx((1.0, 2.0, np.pi / 2))
    assert ref.states([ref.duration])[0, :2] == pytest.approx([1.0 - 0.5, 2.0 + 4.0], abs=1e-6)
