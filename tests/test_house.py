"""The house as a newcomer reads it: every package is listed where the docs say it is, the
import contracts of pyproject.toml (import-linter) hold, and no import circle hides anywhere
(deferred imports inside functions counted: the AST of every module is walked)."""

from __future__ import annotations

import ast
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


# module-level circles inside one package that predate the check (each its owner's to untie); the
# test fails when one is added, and when one of these is gone (then drop it here)
KNOWN_MODULE_CIRCLES = [
    ["vinet_lightning.lit.checkpoint", "vinet_lightning.lit.module"],
    ["vinet_lightning.sim.material", "vinet_lightning.sim.terrain"],
]


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(PKG.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _import_graph() -> dict[str, set[str]]:
    """Module -> the project modules it imports anywhere in its code (top level, in functions,
    under TYPE_CHECKING); ``from pkg import name`` counts as pkg.name when that is a module."""
    files = {_module_name(p): p for p in PKG.rglob("*.py")}
    graph: dict[str, set[str]] = {}
    for mod, path in files.items():
        deps: set[str] = set()
        for node in ast.walk(ast.parse(path.read_text("utf-8"), str(path))):
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    here = mod.split(".") if path.name == "__init__.py" else mod.split(".")[:-1]
                    here = here[: len(here) - (node.level - 1)]
                    base = ".".join(here + ([node.module] if node.module else []))
                names = [
                    f"{base}.{a.name}" if f"{base}.{a.name}" in files else base for a in node.names
                ]
            else:
                continue
            for name in names:
                while name and name not in files:  # an attribute: the module that holds it
                    name = name.rpartition(".")[0]
                if name and name != mod:
                    deps.add(name)
        graph[mod] = deps
    return graph


def _circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components with more than one node (Tarjan, iterative)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    out: list[list[str]] = []
    for root in sorted(graph):
        if root in index:
            continue
        work = [(root, iter(sorted(graph[root])))]
        index[root] = low[root] = len(index)
        stack.append(root)
        on_stack.add(root)
        while work:
            v, it = work[-1]
            w = next(it, None)
            if w is not None:
                if w not in index:
                    index[w] = low[w] = len(index)
                    stack.append(w)
                    on_stack.add(w)
                    work.append((w, iter(sorted(graph.get(w, ())))))
                elif w in on_stack:
                    low[v] = min(low[v], index[w])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[v])
            if low[v] == index[v]:
                comp = []
                while True:
                    w = stack.pop()
                    on_stack.discard(w)
                    comp.append(w)
                    if w == v:
                        break
                if len(comp) > 1:
                    out.append(sorted(comp))
    return sorted(out)


def _unit(module: str) -> str:
    """The package (vinet_lightning.<pkg>) or base module a module belongs to."""
    return ".".join(module.split(".")[:2])


def test_the_circle_finder_finds_a_circle():
    assert _circles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert _circles({"a": {"b"}, "b": set()}) == []


def test_no_import_circle_among_the_packages_deferred_imports_counted():
    packages: dict[str, set[str]] = {}
    for mod, deps in _import_graph().items():
        packages.setdefault(_unit(mod), set()).update(
            _unit(d) for d in deps if _unit(d) != _unit(mod)
        )
    assert _circles(packages) == []


def test_no_new_import_circle_among_the_modules_deferred_imports_counted():
    graph = _import_graph()
    assert "vinet_lightning.data.datamodule" in graph["vinet_lightning.data"]  # in a function
    assert _circles(graph) == KNOWN_MODULE_CIRCLES
