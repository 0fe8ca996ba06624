"""`nav navigate --bundle`: the course driven by the on-robot runtime (runtime/) from a bundle."""

from __future__ import annotations

import json

from vinet_lightning.nav.__main__ import main


def test_navigate_runs_the_runtime_from_the_bundle(bundle, trained, tmp_path, capsys):
    _, _, controllers = trained
    main(
        [
            "navigate",
            "--controllers",
            str(controllers),
            "--labels",
            "paper",
            "--references",
            "lane_change",
            "--seeds",
            "0",
            "--baselines",
            "mulch",
            "--bundle",
            str(bundle),
            "--out-dir",
            str(tmp_path),
            "--quiet",
        ]
    )
    out = capsys.readouterr().out
    assert f"adaptive (runtime, {bundle.name})" in out
    doc = json.loads((tmp_path / "mulch_soil_artificial_grass.json").read_text())
    text = json.dumps(doc)
    assert "adaptive (runtime" in text and "baseline mulch" in text
    assert "predictions (" in out  # the runtime classified the live camera frames
