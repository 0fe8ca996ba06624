"""The champion gate that means something (issue 30): ``metrics_min_over`` (a run metric must
exceed another of the same run), on hand-made runs and versions in a real sqlite MLflow store;
``promote --else-alias`` gives a refused version ``candidate`` instead, as the demo's step 7."""

from __future__ import annotations

import pytest
import yaml

from vinet_lightning.config import repo_root
from vinet_lightning.errors import ConfigError, UserError
from vinet_lightning.registry.__main__ import main
from vinet_lightning.registry.policy import evaluate, load_policy
from vinet_lightning.registry.promote import PolicyRefusal, promote, promote_or
from vinet_lightning.registry.store import open_store
from vinet_lightning.registry.versions import get_version

DEMO_POLICY = repo_root() / "conf/registry/demo_policy.yaml"
GATE = {"champion": {"metrics_min_over": {"test/acc_unknown": "test/majority_baseline"}}}


@pytest.fixture
def store(tmp_path):
    return open_store(f"sqlite:///{tmp_path / 'mlflow.db'}")


def _version(store, metrics: dict[str, float], name: str = "vinet") -> str:
    """A hand-made run with ``metrics`` and a version of ``name`` from it, with two controllers
    that track well (what the demo policy's other rules ask for)."""
    c = store.client
    run = c.create_run(store.experiment_id("gate"))
    for k, v in metrics.items():
        c.log_metric(run.info.run_id, k, v)
    if not c.search_registered_models(f"name = '{name}'"):
        c.create_registered_model(name)
    tags = {
        "controllers": "soil,mulch",
        "tracking_rmse.soil": "0.01",
        "tracking_rmse.mulch": "0.02",
    }
    mv = c.create_model_version(
        name, f"{run.info.artifact_uri}/model", run_id=run.info.run_id, tags=tags
    )
    return str(mv.version)


def _policy(tmp_path, rules: dict) -> str:
    path = tmp_path / "policy.yaml"
    path.write_text(yaml.safe_dump(rules))
    return str(path)


def _aliases(store, name: str = "vinet") -> dict[str, str]:
    return {a: str(v) for a, v in store.client.get_registered_model(name).aliases.items()}


def test_metrics_min_over_needs_strictly_more_and_names_a_missing_metric(tmp_path):
    rules = load_policy(_policy(tmp_path, GATE)).aliases["champion"]
    assert rules.metrics_min_over == {"test/acc_unknown": "test/majority_baseline"}

    def check(metrics):
        (c,) = evaluate(rules, metrics, [], [], {})
        return c

    above = check({"test/acc_unknown": 0.5, "test/majority_baseline": 0.344})
    assert above.ok is True and above.rule == "test/acc_unknown > test/majority_baseline"
    assert above.value == "0.5 vs 0.344"
    assert check({"test/acc_unknown": 0.344, "test/majority_baseline": 0.344}).ok is False
    assert check({"test/acc_unknown": 0.2, "test/majority_baseline": 0.344}).ok is False
    miss = check({"test/acc_unknown": 0.9})
    assert miss.ok is None and "'test/majority_baseline'" in miss.why
    assert "'test/acc_unknown'" not in miss.why


@pytest.mark.parametrize("bad", [0.3, "", "test/acc_unknown", ["test/acc"]])
def test_a_bad_metrics_min_over_names_the_file_and_field(tmp_path, bad):
    path = _policy(tmp_path, {"champion": {"metrics_min_over": {"test/acc_unknown": bad}}})
    with pytest.raises(ConfigError, match=r"champion\.metrics_min_over\.test/acc_unknown"):
        load_policy(path)


def test_a_model_at_or_below_the_majority_is_not_promoted(store, tmp_path):
    policy = _policy(tmp_path, GATE)
    good = _version(store, {"test/acc_unknown": 0.6, "test/majority_baseline": 0.344})
    promote(store, "vinet", good, "champion", policy, say=lambda m: None)
    assert _aliases(store) == {"champion": good}
    for acc in (0.344, 0.1):
        v = _version(store, {"test/acc_unknown": acc, "test/majority_baseline": 0.344})
        with pytest.raises(PolicyRefusal) as err:
            promote(store, "vinet", "latest", "champion", policy, say=lambda m: None)
        assert err.value.version == v
        assert "test/acc_unknown > test/majority_baseline" in str(err.value)
        assert _aliases(store) == {"champion": good}  # the earlier champion stays


def test_a_missing_metric_is_a_refusal_of_its_own_even_with_a_fallback(store, tmp_path):
    policy = _policy(tmp_path, GATE)
    _version(store, {"test/acc_unknown": 0.6})  # the test step logged no majority baseline
    with pytest.raises(UserError) as err:
        promote_or(store, "vinet", "latest", "champion", "candidate", policy, say=lambda m: None)
    assert not isinstance(err.value, PolicyRefusal)
    assert "cannot be checked" in str(err.value) and "test/majority_baseline" in str(err.value)
    assert _aliases(store) == {}


def test_promote_or_gives_a_refused_version_the_fallback_and_says_so(store, tmp_path):
    policy = _policy(tmp_path, {**GATE, "candidate": {"metrics_min": {"val/acc": 0.5}}})
    good = _version(store, {"test/acc_unknown": 0.6, "test/majority_baseline": 0.3, "val/acc": 1})
    said: list[str] = []
    assert promote_or(store, "vinet", good, "champion", "candidate", policy, said.append) == (
        "vinet@champion"
    )
    weak = _version(store, {"test/acc_unknown": 0.2, "test/majority_baseline": 0.3, "val/acc": 1})
    said.clear()
    assert promote_or(store, "vinet", "latest", "champion", "candidate", policy, said.append) == (
        "vinet@candidate"
    )
    assert _aliases(store) == {"champion": good, "candidate": weak}
    (line,) = [s for s in said if "is not champion" in s]
    assert f"version {weak}" in line and "vinet@candidate" in line and "0.2 vs 0.3" in line
    # the fallback's own rules still hold: a version failing both takes neither
    _version(store, {"test/acc_unknown": 0.2, "test/majority_baseline": 0.3, "val/acc": 0.1})
    with pytest.raises(PolicyRefusal, match="for alias 'candidate'"):
        promote_or(store, "vinet", "latest", "champion", "candidate", policy, said.append)
    assert _aliases(store) == {"champion": good, "candidate": weak}


def _demo_step_7(store, tmp_path, capsys) -> tuple[str, str]:
    """The Makefile's promote line against the shipped demo policy; (ref written, stdout)."""
    out = tmp_path / "demo" / "model_ref"
    capsys.readouterr()
    main(["--tracking-uri", store.uri, "promote", "vinet", "latest", "--alias", "champion",
          "--else-alias", "candidate", "--policy", str(DEMO_POLICY),
          "--ref-out", str(out)])  # fmt: skip
    return out.read_text().strip(), capsys.readouterr().out


def test_the_demo_step_deploys_champion_or_else_candidate(store, tmp_path, capsys):
    base = {"val/acc": 0.9, "test/majority_baseline": 0.344}
    v1 = _version(store, {**base, "test/acc_unknown": 0.5})
    ref, out = _demo_step_7(store, tmp_path, capsys)
    assert ref == "vinet@champion" and "is not champion" not in out
    v2 = _version(store, {**base, "test/acc_unknown": 0.3})
    ref, out = _demo_step_7(store, tmp_path, capsys)
    assert ref == "vinet@candidate"
    assert len([ln for ln in out.splitlines() if "is not champion" in ln]) == 1
    assert _aliases(store) == {"champion": v1, "candidate": v2}
    # what the following steps (show, deploy) resolve: the version just registered
    assert str(get_version(store, ref).version) == v2


def test_the_demo_policy_has_no_rule_that_cannot_fail():
    rules = load_policy(DEMO_POLICY).aliases["champion"]
    assert rules.metrics_min_over == {"test/acc_unknown": "test/majority_baseline"}
    assert all(bound > 0 for bound in rules.metrics_min.values())


def test_force_and_else_alias_exclude_each_other(store, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--tracking-uri", store.uri, "promote", "vinet", "1", "--alias", "champion",
              "--else-alias", "candidate", "--force"])  # fmt: skip
    assert exc.value.code == 2
    assert "--force and --else-alias" in capsys.readouterr().err
