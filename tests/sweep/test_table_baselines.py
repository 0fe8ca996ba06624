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
