"""The cache fingerprint covers the code that makes samples: a change in a copy of the tree gives
a new fingerprint; comments and docstrings do not."""

from __future__ import annotations

import shutil
import subprocess
import sys

import pytest

from vinet_lightning.config import repo_root
from vinet_lightning.preprocess.code_digest import code_digest, sample_modules

_PRINT = (
    "from vinet_lightning.preprocess.settings import load_prep_config; "
    "import vinet_lightning; print(vinet_lightning.__file__); "
    "print(load_prep_config().fingerprint())"
)


@pytest.fixture
def tree(tmp_path):
    """A copy of the checkout's src/, conf/ and pyproject.toml."""
    root = repo_root()
    for part in ("src", "conf"):
        shutil.copytree(root / part, tmp_path / part, ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copy(root / "pyproject.toml", tmp_path / "pyproject.toml")
    return tmp_path


def _fingerprint(tree) -> str:
    env = {"PYTHONPATH": str(tree / "src"), "PATH": "/usr/bin:/bin", "HF_HUB_OFFLINE": "1"}
    out = subprocess.run(
        [sys.executable, "-c", _PRINT],
        env=env,
        capture_output=True,
        text=True,
        check=True,
        cwd=tree,
    ).stdout.split()
    assert out[0].startswith(str(tree / "src")), out  # the copy, not the installed package
    return out[1]


def test_the_sample_modules_are_found_from_the_imports():
    mods = sample_modules()
    for name in ("logs.reader", "logs.streams", "logs.topics", "logs.semantic"):
        assert f"vinet_lightning.{name}" in mods
    for name in ("resample", "geometry", "samples"):
        assert f"vinet_lightning.preprocess.{name}" in mods
    assert "vinet_lightning.data.cache" not in mods and "vinet_lightning.lit.module" not in mods


def test_a_code_change_in_a_copy_of_the_tree_changes_the_fingerprint(tree):
    base = _fingerprint(tree)
    resample = tree / "src/vinet_lightning/preprocess/resample.py"
    text = resample.read_text("utf-8")
    # a comment and a docstring line: same code, same fingerprint
    resample.write_text("# a comment\n" + text.replace('"""', '"""Reworded. ', 1), "utf-8")
    assert code_digest(tree / "src/vinet_lightning") == code_digest(
        repo_root() / "src/vinet_lightning"
    )
    assert _fingerprint(tree) == base
    # a change to what the code does: a new fingerprint (the cache rebuilds)
    geometry = tree / "src/vinet_lightning/preprocess/geometry.py"
    geometry.write_text(geometry.read_text("utf-8") + "\n_EPS = 1e-9\n", "utf-8")
    assert _fingerprint(tree) != base
