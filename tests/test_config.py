"""The shared config loader: typed dataclasses from YAML with errors that name the field."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import pytest

from vinet_lightning.config import conf_dir, from_dict, load_yaml
from vinet_lightning.errors import ConfigError


@dataclass
class _Inner:
    rate_hz: float
    kind: Literal["a", "b"] = "a"

    def __post_init__(self) -> None:
        if self.rate_hz <= 0:
            raise ConfigError(f"rate_hz: must be > 0, got {self.rate_hz}")


@dataclass
class _Outer:
    name: str
    inner: _Inner
    sizes: list[int] = field(default_factory=list)


def test_from_dict_builds_nested_types():
    out = from_dict(_Outer, {"name": "x", "inner": {"rate_hz": 3}, "sizes": [1, 2]}, "f.yaml")
    assert out.inner.rate_hz == 3.0 and isinstance(out.inner.rate_hz, float)
    assert out.sizes == [1, 2]


@pytest.mark.parametrize(
    ("data", "needle"),
    [
        (
            {"name": "x", "inner": {"rate_hz": 1}, "bogus": 1},
            "unknown field(s) bogus; valid fields: inner, name, sizes",
        ),
        ({"name": "x"}, "missing required field 'inner'"),
        ({"name": "x", "inner": {"rate_hz": "fast"}}, "f.yaml.inner.rate_hz: expected a number"),
        (
            {"name": "x", "inner": {"rate_hz": 1, "kind": "c"}},
            "f.yaml.inner.kind: 'c' is not one of 'a', 'b'",
        ),
        ({"name": "x", "inner": {"rate_hz": -1}}, "f.yaml.inner.rate_hz: must be > 0"),
    ],
)
def test_from_dict_errors_name_the_field(data, needle):
    with pytest.raises(ConfigError) as exc:
        from_dict(_Outer, data, "f.yaml")
    assert needle in str(exc.value)


def test_load_yaml_reports_file_and_line(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("a: 1\nb: [1, 2\n")
    with pytest.raises(ConfigError, match=r"bad.yaml \(line \d+, column \d+\): malformed YAML"):
        load_yaml(bad)
    with pytest.raises(ConfigError, match="no such file"):
        load_yaml(tmp_path / "missing.yaml")


def test_conf_dir_is_the_checkout_conf():
    assert (conf_dir() / "sim").is_dir()


def test_atomic_path_leaves_nothing_on_failure(tmp_path):
    from vinet_lightning.atomic import atomic_path, atomic_write_text, check_overwrite
    from vinet_lightning.errors import UserError

    target = tmp_path / "out.txt"
    with pytest.raises(RuntimeError):
        with atomic_path(target) as tmp:
            tmp.write_text("partial")
            raise RuntimeError("crash mid-write")
    assert not target.exists() and list(tmp_path.iterdir()) == []
    atomic_write_text(target, "done")
    assert target.read_text() == "done"
    with pytest.raises(UserError, match="--force"):
        check_overwrite(target, force=False)
    check_overwrite(target, force=True)
