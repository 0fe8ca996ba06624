"""sweep/analysis/frozen.py (coupling-frozen): the predictions' verdicts from hand-made results, and the
heads' regularisation chosen on validation data."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
from analysis_helpers import analysis, refused

from vinet_lightning.sweep.analysis import frozen


def _cell(imu: float, image: float, fusion: float) -> dict:
    return {m: {"acc_unknown": a} for m, a in (("imu", imu), ("image", image), ("fusion", fusion))}


def _dataset(gains, imu=0.5):
    seeds = {str(i): _cell(imu, 0.4, imu + g) for i, g in enumerate(gains)}
    g = np.asarray(gains)
    return {
        **seeds,
        "gain": {
            "values": gains,
            "mean": float(g.mean()),
            "ci95": 4.303 * float(g.std(ddof=1)) / 3**0.5,
        },
    }


def _line(text: str, p: str) -> str:
    return next(ln for ln in text.splitlines() if ln.startswith(f"- {p} "))


def test_prediction_verdicts():
    bcf = frozen
    res = {
        "paper_rho0": _dataset([0.01, -0.01, 0.0]),
        "paper_rho0.5": _dataset([0.05, 0.06, 0.07]),
        "paper_rho1": _dataset([0.10, 0.12, 0.11]),
    }
    text = "\n".join(bcf._predictions(res))
    assert (
        "P1 (|G| < 0.05 under permuted and at rho 0): confirmed for rho 0; the rest not run" in text
    )
    # each step's per-seed difference (+0.05 +- 0.025, +0.06 +- 0.043) lies above 0
    assert "P2 (G(1) > G(0.5) > G(0)): confirmed — " in text
    assert "G(1) - G(0.5) +0.050 ± 0.025 (rises), G(0.5) - G(0) +0.060 ± 0.043 (rises)" in text
    assert "P4 (IMU the same in every condition of a catalog): confirmed" in text
    res["paper_rho0"] = _dataset([0.2, 0.21, 0.19], imu=0.3)  # a gain at rho 0; the IMU moved
    text = "\n".join(bcf._predictions(res))
    assert "P1 (|G| < 0.05 under permuted and at rho 0): refuted for rho 0" in text
    assert "P2 (G(1) > G(0.5) > G(0)): refuted (G(0.5) - G(0) < 0" in text
    assert "P4 (IMU the same in every condition of a catalog): refuted" in text


def test_p1_judges_the_interval_not_the_mean():
    bcf = frozen
    # mean +0.020 inside the band, but its interval (+-0.108) straddles it
    res = {"paper_rho0": _dataset([0.04, -0.03, 0.05])}
    p1 = _line("\n".join(bcf._predictions(res)), "P1")
    assert p1.startswith(
        "- P1 (|G| < 0.05 under permuted and at rho 0): undecided (the interval straddles the "
        "band) for rho 0; the rest not run"
    )
    assert "G(rho 0) +0.020 ± 0.108 (straddles ±0.05)" in p1
    # mean +0.083 beyond the band, interval straddling it: not refuted either
    res = {"paper_rho0": _dataset([0.2, -0.05, 0.1])}
    assert "undecided (the interval straddles the band)" in _line(
        "\n".join(bcf._predictions(res)), "P1"
    )
    # one case wholly outside refutes even when the other straddles
    res = {
        "paper_rho0": _dataset([0.2, 0.21, 0.19]),
        "paper_permuted": _dataset([0.04, -0.03, 0.05]),
    }
    p1 = _line("\n".join(bcf._predictions(res)), "P1")
    assert p1.startswith("- P1 (|G| < 0.05 under permuted and at rho 0): refuted — ")
    assert "G(rho 0) +0.200 ± 0.025 (outside ±0.05)" in p1 and "(straddles ±0.05)" in p1
    # both wholly inside
    res = {
        "paper_rho0": _dataset([0.01, -0.01, 0.0]),
        "paper_permuted": _dataset([0.0, 0.02, 0.01]),
    }
    assert _line("\n".join(bcf._predictions(res)), "P1").startswith(
        "- P1 (|G| < 0.05 under permuted and at rho 0): confirmed — "
    )


def test_p2_a_step_inside_its_interval_is_on_par():
    bcf = frozen
    res = {
        "paper_rho0": _dataset([0.01, -0.01, 0.0]),
        "paper_rho0.5": _dataset([0.05, 0.06, 0.07]),
        # the means rise (0.087 > 0.060 > 0), but G(1) - G(0.5) per seed is +0.07, -0.02, +0.03
        "paper_rho1": _dataset([0.12, 0.04, 0.10]),
    }
    p2 = _line("\n".join(bcf._predictions(res)), "P2")
    assert p2.startswith("- P2 (G(1) > G(0.5) > G(0)): undecided (G(1) - G(0.5) on par) — ")
    assert "G(1) - G(0.5) +0.027 ± 0.112 (on par), G(0.5) - G(0) +0.060 ± 0.043 (rises)" in p2
    assert "per-seed differences" in p2


def test_p2_pairs_the_seeds():
    bcf = frozen
    # G(1) - G(0.5) is +0.05 on every seed, though the seeds scatter by 0.1: rises, paired
    res = {
        "paper_rho0": _dataset([-0.2, -0.1, 0.0]),
        "paper_rho0.5": _dataset([0.0, 0.1, 0.2]),
        "paper_rho1": _dataset([0.05, 0.15, 0.25]),
    }
    p2 = _line("\n".join(bcf._predictions(res)), "P2")
    assert p2.startswith("- P2 (G(1) > G(0.5) > G(0)): confirmed — ")
    assert "G(1) - G(0.5) +0.050 ± 0.000 (rises)" in p2


def test_p5_between_on_par_and_beyond():
    bcf = frozen
    ends = {"paper_rho0": _dataset([0.0, 0.01, -0.01]), "paper_rho1": _dataset([0.3, 0.31, 0.29])}

    def p5(authored):
        res = {**ends, "paper_authored": _dataset(authored)}
        return _line("\n".join(bcf._predictions(res)), "P5")

    assert p5([0.15, 0.16, 0.14]).startswith(
        "- P5 (authored between rho 0 and rho 1): confirmed (between, beyond the intervals of "
        "both ends) — "
    )
    on_par = p5([0.02, 0.05, -0.04])  # inside G(0)'s reach, well below G(1)
    assert on_par.startswith(
        "- P5 (authored between rho 0 and rho 1): undecided (on par with G(0))"
    )
    assert "G(authored) - G(0) +0.010 ± 0." in on_par and "(on par)" in on_par
    assert "G(authored) - G(1) -0.290 ± 0." in on_par and "(below 0)" in on_par
    assert p5([0.5, 0.52, 0.48]).startswith(
        "- P5 (authored between rho 0 and rho 1): refuted (authored above G(1), beyond the intervals)"
    )
    assert p5([-0.2, -0.21, -0.19]).startswith(
        "- P5 (authored between rho 0 and rho 1): refuted (authored below G(0), beyond the intervals)"
    )


def _result_file(tmp_path: Path, res: dict) -> Path:
    path = tmp_path / "frozen.json"
    body = {
        "results": res,
        "seconds": 12.0,
        "models": {"imu": "IMU", "image": "image", "fusion": "fusion"},
        "c_grid": [0.01, 0.1, 1.0],
        "provenance": {"commit": "0123456789abcdef" * 2 + "01234567", "args": {"datasets": ["x"]}},
    }
    path.write_text(json.dumps(body))
    return path


def test_rejudge_rewrites_the_verdicts_from_the_result_file_alone(tmp_path):
    res = {"paper_rho0": _dataset([0.04, -0.03, 0.05])}
    path = _result_file(tmp_path, res)
    path.with_suffix(".md").write_text("- P1 (|G| < 0.05 under permuted and at rho 0): confirmed\n")
    before = json.loads(path.read_text())
    assert analysis("coupling-frozen", "--rejudge", str(path)) == 0
    md = path.with_suffix(".md").read_text()
    assert "P1 (|G| < 0.05 under permuted and at rho 0): undecided (the interval straddles" in md
    assert "| paper_rho0 | IMU | " in md  # the tables are rewritten from the same results
    assert "results are of commit 0123456789ab" in md
    after = json.loads(path.read_text())
    assert after["provenance"] == before["provenance"] and after["results"] == before["results"]
    (entry,) = after["rejudged"]
    assert entry["args"] == {"rejudge": str(path)} and "commit" in entry
    assert entry["results_of"] == before["provenance"]["commit"]
    assert not (tmp_path / "frozen_gain.png").exists()  # nothing but the md and the record


def test_rejudge_refuses_a_file_that_is_not_a_result(tmp_path, capsys):
    missing = tmp_path / "none.json"
    err = refused(capsys, "coupling-frozen", "--rejudge", str(missing))
    assert re.search(r"none\.json: no such result file", err)
    other = tmp_path / "gain.json"
    other.write_text(json.dumps({"trials": {}, "provenance": {}}))
    err = refused(capsys, "coupling-frozen", "--rejudge", str(other))
    assert re.search(r"gain\.json: not a result file of .*no 'results' or 'models'", err)


def test_head_regularisation_is_chosen_on_validation():
    bcf = frozen
    rng = np.random.default_rng(0)
    x = rng.normal(size=(60, 5))
    y = (x[:, 0] > 0).astype(int)
    acc, c, head = bcf._fit_head(x[:40], y[:40], x[40:], y[40:])
    assert c in bcf.C_GRID
    assert acc == float(np.mean(head.predict(x[40:]) == y[40:])) and acc > 0.8
