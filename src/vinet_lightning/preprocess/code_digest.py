"""The digest of the code that produces samples: part of every cache fingerprint.

A cache entry is only valid for the code that wrote it. The modules that make samples are found,
not listed: ``preprocess/samples.py`` (``process_log``) and every ``vinet_lightning`` module it imports,
transitively (reader, streams, resampling, geometry, patches, pairing, labels, topic maps, …).
Each is hashed as its syntax tree without docstrings, so a change to what the code does rebuilds
the cache while comments, docstrings and formatting do not.
"""

from __future__ import annotations

import ast
import hashlib
from functools import lru_cache
from pathlib import Path

__all__ = ["ROOT_MODULE", "code_digest", "sample_modules"]

#: the module whose code (with its imports) determines the samples
ROOT_MODULE = "vinet_lightning.preprocess.samples"
_PACKAGE = "vinet_lightning"


def _module_file(pkg_dir: Path, module: str) -> Path | None:
    parts = module.split(".")[1:]
    base = pkg_dir.joinpath(*parts)
    for cand in (base.with_suffix(".py"), base / "__init__.py"):
        if cand.is_file():
            return cand
    return None


def _imports(tree: ast.AST, module: str, is_pkg: bool) -> set[str]:
    out: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names if a.name.split(".")[0] == _PACKAGE}
        elif isinstance(node, ast.ImportFrom):
            if node.level:  # relative import
                base = module.split(".") if is_pkg else module.split(".")[:-1]
                base = base[: len(base) - (node.level - 1)]
                name = ".".join(base + ([node.module] if node.module else []))
            else:
                name = node.module or ""
            if name.split(".")[0] == _PACKAGE:
                out.add(name)
                out |= {f"{name}.{a.name}" for a in node.names}  # `from pkg import module`
    return out


def _strip_docstrings(tree: ast.AST) -> ast.AST:
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
            body = node.body
            if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant):
                if isinstance(body[0].value.value, str):
                    node.body = body[1:] or [ast.Pass()]
    return tree


def sample_modules(pkg_dir: Path | None = None) -> dict[str, Path]:
    """Module name -> file of every module in the closure of :data:`ROOT_MODULE`'s imports."""
    pkg = Path(pkg_dir) if pkg_dir else Path(__file__).resolve().parents[1]
    found: dict[str, Path] = {}
    todo = [ROOT_MODULE]
    while todo:
        mod = todo.pop()
        if mod in found:
            continue
        path = _module_file(pkg, mod)
        if path is None:  # a name imported from a module, not a module itself
            continue
        found[mod] = path
        tree = ast.parse(path.read_text("utf-8"), str(path))
        todo += sorted(_imports(tree, mod, path.name == "__init__.py") - set(found))
    return dict(sorted(found.items()))


@lru_cache(maxsize=4)
def _digest(pkg_dir: str) -> str:
    h = hashlib.blake2b(digest_size=8)
    for mod, path in sample_modules(Path(pkg_dir)).items():
        tree = _strip_docstrings(ast.parse(path.read_text("utf-8"), str(path)))
        h.update(mod.encode() + b"\0" + ast.dump(tree).encode() + b"\0")
    return h.hexdigest()


def code_digest(pkg_dir: str | Path | None = None) -> str:
    """16 hex digits over the sample-producing modules of the package in ``pkg_dir`` (default:
    this installed package); computed once per process."""
    pkg = Path(pkg_dir) if pkg_dir else Path(__file__).resolve().parents[1]
    return _digest(str(pkg.resolve()))
