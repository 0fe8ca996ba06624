"""Two real controllers (black carpet, mulch) fitted on short simulated excitation runs."""

from __future__ import annotations

import pytest

from vinet_lightning.control.gp import GPSettings
from vinet_lightning.nav.fit import fit_controllers

# cheap but real: 30 s of excitation (600 pairs), the likelihood on 150 of them, no restarts
FAST_GP = GPSettings(restarts=0, max_iter=100, hyperopt_points=150, min_points=30)


@pytest.fixture(scope="session")
def bundles(tmp_path_factory):
    out = tmp_path_factory.mktemp("controllers")
    fit_controllers(
        out,
        ["black_carpet", "mulch"],
        duration_s=30.0,
        seed=0,
        gp_settings=FAST_GP,
        torchscript=False,
    )
    return out


@pytest.fixture(scope="session")
def controllers(bundles):
    from vinet_lightning.nav.fit import load_controllers

    return load_controllers(bundles)
