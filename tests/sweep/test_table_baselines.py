"""Every results table shows, beside a test accuracy, the majority baseline, balanced accuracy and
navigation regret of its cells (from the trials' logged metrics; a real in-memory Optuna study)."""

from __future__ import annotations

import optuna
from sweep_helpers import write_spec

from vinet_lightning.sweep.results import render_tables
from vinet_lightning.sweep.spec import load_spec


def test_table_has_baseline_columns_beside_accuracy(tmp_path):
    spec = load_spec(
        write_spec(
            tmp_path,
            "t",
            seeds=[0, 1],
            table={"rows": ["model.net.shared_dim"], "metrics": ["test/acc_unknown", "val/acc"]},
        )
    )
    study = optuna.create_study(direction="maximize")
    for i, cell in enumerate(spec.cells()):
        t = study.ask()
        t.set_user_attr("group", cell.group)
        t.set_user_attr(
            "metrics",
            {
                "test/acc_unknown": 0.4 + 0.01 * i,
                "val/acc": 0.9,
                "test/majority_baseline": 0.485,
                "test/balanced_acc": 0.29,
                "test/regret": 2.7,
            },
        )
        study.tell(t, 0.9)
    md = render_tables(study, spec)
    text = next(v for k, v in md.items() if k.endswith(".md"))
    header = next(line for line in text.splitlines() if "majority baseline" in line)
    for col in ("test/acc_unknown", "majority baseline", "balanced acc", "nav regret"):
        assert col in header, header
    assert "0.485" in text and "2.700" in text
    assert spec.settings_for({}, 3)["data.init_args.seed"] == 3  # seeds vary the split too


def test_versus_paper_figure_puts_ours_beside_the_paper_and_the_baseline(tmp_path):
    from vinet_lightning.sweep.plots import versus_paper, write_plots

    spec = load_spec(
        write_spec(
            tmp_path,
            "vp",
            seeds=[0, 1],
            table={
                "rows": ["model.net.shared_dim"],
                "metrics": ["test/acc_unknown", "val/acc"],
                "paper": [{"where": {"model.net.shared_dim": 32}, "value": 0.7171}],
            },
        )
    )
    study = optuna.create_study(direction="maximize")
    acc = {(16, 0): 0.30, (16, 1): 0.40, (32, 0): 0.60, (32, 1): 0.64}
    for cell in spec.cells():
        t = study.ask()
        t.set_user_attr("group", cell.group)
        dim, seed = cell.params["model.net.shared_dim"], cell.seed
        t.set_user_attr(
            "metrics",
            {"test/acc_unknown": acc[dim, seed], "val/acc": 0.9, "test/majority_baseline": 0.5},
        )
        study.tell(t, 0.9)
    points = {p["label"]: p for p in versus_paper(study, spec)}
    assert set(points) == {"16", "32"}
    assert abs(points["16"]["mean"] - 0.35) < 1e-9 and abs(points["32"]["mean"] - 0.62) < 1e-9
    assert abs(points["16"]["std"] - 0.0707107) < 1e-6
    assert points["16"]["paper"] is None and points["32"]["paper"] == 0.7171
    assert points["32"]["majority"] == 0.5
    files = write_plots(study, spec, tmp_path / "out")
    assert (tmp_path / "out" / "vs_paper.png") in files
    assert (tmp_path / "out" / "vs_paper.png").stat().st_size > 0
