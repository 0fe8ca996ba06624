"""A wrong sweep spec is one ConfigError naming the file and the field, read through the same
``config.from_dict`` as every other setting; a right one parses to what the file says."""

from __future__ import annotations

import pytest
from sweep_helpers import write_spec

from vinet_lightning.errors import ConfigError
from vinet_lightning.sweep.spec import load_spec

FLOAT = {"type": "float", "low": 0.1, "high": 1.0}
ARM = {"arm": {"a": {"config": ["x.yaml"]}}}

# name -> (top-level overrides, field the message must name, what it must say)
CASES = {
    "top_key": ({"grids": {"a": [1]}}, "grids", "valid fields: base"),
    "no_base": ({"base": []}, "base", "give the training --config fragments"),
    "base_str": ({"base": "conf/x.yaml"}, "base", "expected a list"),
    "choices_list": ({"choices": [1]}, "choices", "expected a mapping"),
    "choice_empty": ({"choices": {"arm": {}}}, "choices.arm", "non-empty mapping"),
    "choice_key": (
        {"choices": {"arm": {"a": {"conf": ["x"]}}}, "grid": {"arm": ["a"]}},
        "choices.arm.a",
        "unknown field(s) conf",
    ),
    "choice_cmd": (
        {"choices": {"arm": {"a": {"command": "test"}}}, "grid": {"arm": ["a"]}},
        "choices.arm.a.command",
        "'test' is not one of",
    ),
    "choice_set": (
        {"choices": {"arm": {"a": {"set": [1]}}}, "grid": {"arm": ["a"]}},
        "choices.arm.a.set",
        "expected a mapping",
    ),
    "grid_not_choice": ({"choices": ARM, "grid": {"arm": ["b"]}}, "grid.arm", "not among"),
    "grid_compound": ({"grid": {"model.x": [[1, 2]]}}, "grid.model.x", "use a choice"),
    "grid_and_search": ({"search": {"model.lr": FLOAT}}, "grid/search", "exactly one of"),
    "search_type": (
        {"grid": None, "search": {"model.lr": {"type": "normal"}}},
        "search.model.lr.type",
        "'normal' is not one of",
    ),
    "search_range": (
        {"grid": None, "search": {"model.lr": {**FLOAT, "low": 1, "high": 0.1}}},
        "search.model.lr",
        "empty range",
    ),
    "search_nonnum": (
        {"grid": None, "search": {"model.lr": {**FLOAT, "low": "a"}}},
        "search.model.lr",
        "needs numeric low and high",
    ),
    "search_log": (
        {"grid": None, "search": {"model.lr": {**FLOAT, "low": 0, "log": True}}},
        "search.model.lr",
        "log: true needs low > 0",
    ),
    "seeds_empty": ({"seeds": []}, "seeds", "at least one seed"),
    "seeds_type": ({"seeds": [0, "one"]}, "seeds[1]", "expected an integer"),
    "objective_missing": ({"objective": None}, "objective", "metric: val/acc"),
    "objective_dir": (
        {"objective": {"metric": "val/acc", "direction": "up"}},
        "objective.direction",
        "'up' is not one of",
    ),
    "pruner": ({"pruner": "fast"}, "pruner.type", "'fast' is not one of"),
    "sampler_grid": ({"sampler": "tpe"}, "sampler", "a grid sweep uses sampler: grid"),
    "heartbeat": ({"heartbeat": {"interval": 5, "grace": 2}}, "heartbeat", "grace > interval"),
    "retries": ({"retries": "twice"}, "retries", "expected an integer"),
    "fixed": ({"fixed": [1]}, "fixed", "expected a mapping"),
    "table_row": ({"table": {"rows": ["nope"]}}, "table", "'nope' is not a parameter"),
    "table_paper": (
        {"table": {"rows": ["model.net.shared_dim"], "paper": [{"value": 1}]}},
        "table.paper[0]",
        "missing required field 'where'",
    ),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_bad_spec_names_file_and_field(tmp_path, name):
    overrides, field, says = CASES[name]
    path = write_spec(tmp_path, name, **overrides)
    with pytest.raises(ConfigError) as info:
        load_spec(path)
    msg = str(info.value)
    assert msg.startswith(f"{path}: ") and field in msg, msg
    assert says in msg and "\n" not in msg, msg


def test_not_a_mapping_and_bad_yaml(tmp_path):
    top = tmp_path / "top.yaml"
    top.write_text("- 1\n", encoding="utf-8")
    with pytest.raises(ConfigError, match=rf"^{top}: expected a mapping at the top$"):
        load_spec(top)
    bad = tmp_path / "bad.yaml"
    bad.write_text("grid: [1\n", encoding="utf-8")
    with pytest.raises(ConfigError, match=rf"^{bad} \(line 2, column 1\): malformed YAML"):
        load_spec(bad)


def test_a_search_spec_parses_to_what_it_says(tmp_path):
    """Strings YAML reads for 1e-3 (no dot) are numbers here; options and tables keep labels."""
    path = write_spec(
        tmp_path,
        "ok",
        grid=None,
        search={"model.lr": {"type": "float", "low": "1e-5", "high": 3.0e-3, "log": True}},
        sampler={"type": "tpe", "n_trials": 4},
        pruner="median",
        table={"rows": ["model.lr"], "labels": {"model.lr": "learning rate"}},
        heartbeat={"interval": 2},
        seeds=[3, 4],
    )
    spec = load_spec(path)
    d = spec.search["model.lr"]
    assert (d.kind, d.low, d.high, d.log) == ("float", 1e-5, 3.0e-3, True)
    assert spec.n_trials == 4 and spec.pruner == {"type": "median"} and spec.seeds == (3, 4)
    assert (spec.heartbeat_interval, spec.grace_period) == (2, 6)
    assert spec.table.labels == {"model.lr": "learning rate"} and spec.experiment == "sweep-ok"


def test_choice_options_become_choices(tmp_path):
    path = write_spec(
        tmp_path,
        "arms",
        choices={"arm": {"svm": {"command": "svm", "config": "a.yaml"}, "net": None}},
        grid={"arm": ["svm", "net"]},
    )
    spec = load_spec(path)
    assert spec.choices["arm"]["svm"].config == ("a.yaml",)
    assert spec.command_for({"arm": "svm"}) == "svm" and spec.command_for({"arm": "net"}) == "fit"
    assert [c.params for c in spec.cells()] == [{"arm": "svm"}, {"arm": "net"}]
