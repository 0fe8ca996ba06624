"""The house as a newcomer reads it: every package is listed in the package map of
docs/architecture.md, the import contracts of pyproject.toml (import-linter) hold, and no import
circle hides anywhere (deferred imports inside functions counted: the AST of every module is
walked)."""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PKG = ROOT / "src" / "vinet_lightning"
# the one import-graph reader (tests/house_graph.py); bench/bench_house.py sizes the house with it
sys.path.insert(0, str(ROOT / "bench"))
from bench_house import size  # noqa: E402
from house_graph import circles, import_graph, package_graph  # noqa: E402


def _packages() -> list[str]:
    return sorted(p.parent.name for p in PKG.glob("*/__init__.py"))


def _where_things_live() -> str:
    text = (ROOT / "docs" / "architecture.md").read_text()
    m = re.search(r"^## Where things live\n(.*?)(?=^## |\Z)", text, re.S | re.M)
    assert m, "docs/architecture.md has no '## Where things live' section"
    return m.group(1)


def test_every_package_is_listed_in_the_package_map():
    block = _where_things_live()
    missing = [p for p in _packages() if not re.search(rf"^\s+{re.escape(p)}/\s", block, re.M)]
    assert not missing, f"docs/architecture.md 'Where things live' does not list: {missing}"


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


# module-level circles inside one package that predate the check (each its owner's to untie); the
# test fails when one is added, and when one of these is gone (then drop it here)
KNOWN_MODULE_CIRCLES: list[list[str]] = []


def test_the_circle_finder_finds_a_circle():
    assert circles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert circles({"a": {"b"}, "b": set()}) == []


def test_no_import_circle_among_the_packages_deferred_imports_counted():
    assert circles(package_graph(import_graph(PKG))) == []


def test_no_new_import_circle_among_the_modules_deferred_imports_counted():
    graph = import_graph(PKG)
    assert "vinet_lightning.data.datamodule" in graph["vinet_lightning.data"]  # in a function
    assert circles(graph) == KNOWN_MODULE_CIRCLES


# the one lazy module __getattr__ kept (issue 29: a lazy face stays only where it saves > 0.5 s,
# measured by bench/bench_cli_startup.py and written beside it)
LAZY_FACES = ["src/vinet_lightning/data/__init__.py"]


def test_no_lazy_face_but_the_measured_one_and_every_command_line_short():
    house = size(ROOT)
    assert house["lazy_getattr_faces"] == LAZY_FACES
    too_long = {path: n for path, n in house["cli_lines"].items() if n > 120}
    assert not too_long, f"a __main__.py parses and calls one function (<= 120 lines): {too_long}"


def test_every_command_line_exposes_its_parser():
    for main in sorted(PKG.rglob("__main__.py")):
        if main.parent == PKG:  # the training CLI: LightningCLI's parser, lit.cli.build_parser
            main = PKG / "lit" / "cli.py"
        where = [main.parent / "arguments.py", main]
        assert any(p.is_file() and "\ndef build_parser(" in p.read_text() for p in where), (
            f"{main.relative_to(ROOT)}: expose the parser as build_parser() (in arguments.py)"
        )
