"""The house as a newcomer reads it: every package is listed where the docs say it is, and the
import contracts of pyproject.toml (import-linter) hold."""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PKG = ROOT / "src" / "vinet_lightning"


def _packages() -> list[str]:
    return sorted(p.parent.name for p in PKG.glob("*/__init__.py"))


def _where_things_live() -> str:
    text = (ROOT / "README.md").read_text()
    m = re.search(r"^## Where things live\n(.*?)(?=^## |\Z)", text, re.S | re.M)
    assert m, "README.md has no '## Where things live' section"
    return m.group(1)


def test_every_package_is_listed_in_the_readme():
    block = _where_things_live()
    missing = [p for p in _packages() if not re.search(rf"^\s+{re.escape(p)}/\s", block, re.M)]
    assert not missing, f"README.md 'Where things live' does not list: {missing}"


def test_every_package_is_described_in_docs_architecture():
    text = (ROOT / "docs" / "architecture.md").read_text()
    missing = [p for p in _packages() if f"`{p}/`" not in text and f"{p}/" not in text]
    assert not missing, f"docs/architecture.md does not describe: {missing}"


def test_import_contracts_hold():
    exe = shutil.which("lint-imports", path=str(Path(sys.executable).parent))
    if exe is None:
        pytest.fail("lint-imports is missing: `make setup` installs import-linter (the dev extra)")
    out = subprocess.run([exe, "--no-cache"], cwd=ROOT, capture_output=True, text=True)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-2000:]
    assert "0 broken" in out.stdout
