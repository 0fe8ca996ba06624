"""sweep/analysis/diagnosis.py (coupling-diagnosis, issue 18): the parameter-space part on the real
paper-like material catalog and its eq. (1) table, and the nearest-centroid failure it found
(a centroid near the known terrains' mean attracts samples far from every class)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from analysis_helpers import analysis

from vinet_lightning.sweep.analysis import probe

ROOT = Path(__file__).resolve().parents[3]


def test_parameter_spaces_of_the_material_catalog(tmp_path):
    out = tmp_path / "diag.json"
    assert analysis("coupling-diagnosis", "--no-lite0", "--out", str(out)) == 0
    body = json.loads(out.read_text())
    assert body["provenance"]["args"]["no_lite0"] is True
    rows = body["unknown"]
    from vinet_lightning.terrains import load_catalog

    cat = load_catalog("paper_material")
    assert sorted(rows) == sorted(cat.unknown)
    for r in rows.values():
        best = min(r["rmse"], key=r["rmse"].get)
        assert r["label"] == best and r["margin"] >= 1.0
        for space in ("material", "physical", "texture"):
            assert r[space]["nearest"] in cat.known
            assert r[space]["regret"] >= 0.0
            assert (r[space]["regret"] == 0.0) == (r[space]["nearest"] == best)
    assert "| unknown | eq.(1) label |" in out.with_suffix(".md").read_text()


def test_euclidean_centroid_hub_and_cosine():
    rng = np.random.default_rng(0)
    # three known classes: "a" and "b" far out on either side of the known mean, "hub" next to
    # it; an unknown terrain labelled "a" lies off the known terrains' axis, in a's direction:
    # z-scored Euclidean distance sends it to the hub (its projection on a's centroid is less
    # than half that centroid's length), the cosine of the centred features to "a"
    train = {
        "a": rng.normal([2, 0, 0], 0.05, (20, 3)),
        "b": rng.normal([-2, 0, 0], 0.05, (20, 3)),
        "hub": rng.normal([0, 0, 0.3], 0.05, (20, 3)),
    }
    test = {"u": rng.normal([0.6, 0.6, 0.1], 0.02, (10, 3))}
    classes = ["a", "b", "hub"]
    eu = probe.nearest_centroid(train, test, {"u": "a"}, classes, "euclidean")
    co = probe.nearest_centroid(train, test, {"u": "a"}, classes, "cosine")
    assert eu["acc"] == 0.0 and eu["per_terrain"]["u"]["predicted"] == {"hub": 10}
    assert co["acc"] == 1.0
