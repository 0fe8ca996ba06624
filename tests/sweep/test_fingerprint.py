"""A study's identity (issue 30): the fingerprint covers grid, seeds, config files, code and
data; a storage refuses a changed spec naming the fields that differ; an old study is re-stamped.
Real sqlite Optuna storages, real spec files."""

from __future__ import annotations

from pathlib import Path

import pytest

from vinet_lightning.errors import UserError
from vinet_lightning.sweep.spec import FINGERPRINT_VERSION, code_fingerprint, load_spec
from vinet_lightning.sweep.storage import open_storage
from vinet_lightning.sweep.study import DATA_ATTR, FIELDS_ATTR, check_data, open_study

SPEC = """
base: [{base}]
choices:
  imu:
    plain: {{set: {{model.net.shared_dim: 64}}}}
    wide: {{set: {{model.net.shared_dim: {wide}}}}}
grid:
  imu: [plain, wide]
  model.net.sample_rate: {rates}
seeds: {seeds}
objective: {{metric: val/acc}}
"""


def _spec(tmp: Path, name: str = "fp", **kw):
    base = tmp / "base.yaml"
    if not base.exists():
        base.write_text("trainer: {max_epochs: 1}\n")
    values = {"base": str(base), "wide": 128, "rates": [0.5, 1.0], "seeds": [0, 1], **kw}
    path = tmp / "sweeps" / f"{name}.yaml"
    path.parent.mkdir(exist_ok=True)
    path.write_text(SPEC.format(**values))
    return load_spec(path)


@pytest.fixture
def storage(workdir):
    return open_storage(f"sqlite:///{workdir / 'optuna.db'}")


def test_the_fingerprint_differs_for_grid_seeds_choices_and_config_contents(workdir):
    spec = _spec(workdir)
    fp, fields = spec.fingerprint(None), spec.fingerprint_fields(None)
    assert _spec(workdir, rates=[0.5]).fingerprint(None) != fp
    assert _spec(workdir, seeds=[0, 1, 2]).fingerprint(None) != fp
    assert _spec(workdir, wide=256).fingerprint(None) != fp
    assert spec.fingerprint("cpu_smoke") != fp
    assert _spec(workdir).fingerprint(None) == fp  # the same file: the same identity
    (workdir / "base.yaml").write_text("trainer: {max_epochs: 2}\n")
    changed = _spec(workdir).fingerprint_fields(None)
    assert [k for k, v in changed.items() if v != fields[k]] == ["configs"]


def test_shipped_specs_with_equal_fields_but_their_grid_no_longer_share_one():
    a, b = load_spec("shared_dims"), load_spec("sampling_rate")
    fa, fb = a.fingerprint_fields("paper"), b.fingerprint_fields("paper")
    assert [k for k in fa if fa[k] != fb[k]] == ["grid"]
    assert a.fingerprint("paper") != b.fingerprint("paper")


def test_the_code_fingerprint_follows_the_training_packages(tmp_path):
    for name in ("models", "lit", "data", "preprocess", "nav"):
        (tmp_path / name).mkdir()
        (tmp_path / name / "m.py").write_text("x = 1\n")
    before = code_fingerprint(tmp_path)
    (tmp_path / "nav" / "m.py").write_text("x = 2\n")  # not a training package
    code_fingerprint.cache_clear()
    assert code_fingerprint(tmp_path) == before
    (tmp_path / "lit" / "m.py").write_text("x = 2\n")
    code_fingerprint.cache_clear()
    assert code_fingerprint(tmp_path) != before
    code_fingerprint.cache_clear()
    assert len(code_fingerprint()) == 64


def test_a_new_study_is_stamped_and_the_same_spec_resumes(workdir, storage):
    spec = _spec(workdir)
    study = open_study(spec, storage, "s", None)
    attrs = study.user_attrs
    assert attrs["fingerprint_version"] == FINGERPRINT_VERSION
    assert attrs["spec_fingerprint"] == spec.fingerprint(None)
    assert attrs[FIELDS_ATTR] == spec.fingerprint_fields(None)
    again = open_study(
        _spec(workdir), open_storage(f"sqlite:///{workdir / 'optuna.db'}"), "s", None
    )
    assert again.user_attrs == attrs


@pytest.mark.parametrize(
    "change, field",
    [
        ({"rates": [0.5]}, "grid"),
        ({"seeds": [0, 1, 2]}, "seeds"),
        ({"wide": 256}, "choices"),
    ],
)
def test_a_changed_spec_is_refused_naming_the_field(workdir, storage, change, field):
    open_study(_spec(workdir), storage, "s", None)
    with pytest.raises(UserError) as err:
        open_study(_spec(workdir, **change), storage, "s", None)
    msg = str(err.value)
    assert "study 's'" in msg and f": {field} differ" in msg and "--study NAME" in msg
    fresh = open_study(_spec(workdir, **change), storage, "s2", None)  # another name: fine
    kept = open_study(_spec(workdir), storage, "s", None)  # the first study is unchanged
    assert fresh.user_attrs["spec_fingerprint"] != kept.user_attrs["spec_fingerprint"]


def test_a_study_from_before_the_version_is_taken_with_a_line_and_re_stamped(workdir, storage):
    import optuna

    old = optuna.create_study(study_name="old", storage=storage)
    old.set_user_attr("spec_fingerprint", "24809a89390ec897")  # as shared_dims/sampling_rate had
    spec = _spec(workdir)
    lines: list[str] = []
    study = open_study(spec, storage, "old", None, log=lines.append)
    assert len(lines) == 1 and "24809a89390ec897" in lines[0]
    assert spec.fingerprint(None) in lines[0]
    assert study.user_attrs["fingerprint_version"] == FINGERPRINT_VERSION
    assert study.user_attrs["spec_fingerprint"] == spec.fingerprint(None)
    # stamped: from now on it is refused like any other, and no longer warns
    lines.clear()
    open_study(spec, storage, "old", None, log=lines.append)
    assert lines == []
    with pytest.raises(UserError, match="seeds differ"):
        open_study(_spec(workdir, seeds=[3]), storage, "old", None)


def test_a_cell_whose_dataset_changes_is_refused_naming_both(workdir, storage):
    study = open_study(_spec(workdir), storage, "d", None)
    assert check_data(study, "cellA", "aaaa") is None  # first trial of the cell: stamped
    assert check_data(study, "cellA", "aaaa") is None  # a rerun of the cell on the same data
    assert check_data(study, "cellB", "bbbb") is None  # another cell (or seed) may read other
    assert check_data(study, "cellA", "unknown") is None  # not recorded: not judged
    msg = check_data(study, "cellA", "cccc")
    assert msg is not None and "cccc" in msg and "aaaa" in msg and "'d'" in msg
    reloaded = open_study(_spec(workdir), storage, "d", None)
    assert reloaded.user_attrs[DATA_ATTR] == {"cellA": "aaaa", "cellB": "bbbb"}


def test_config_digests_name_a_missing_file(workdir):
    spec = _spec(workdir)
    digests = spec.config_digests(None)
    assert list(digests) == [str(workdir / "base.yaml")]
    assert spec.config_digests("no_such_profile")["conf/profile/no_such_profile.yaml"] == "missing"
