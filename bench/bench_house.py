"""The size of the house: lines per room, import circles, deferred imports, lazy faces, CLIs.

A room is a package of ``src/vinet_lightning`` (its ``.py`` files, subpackages included), the
base modules beside them (``base``), and ``bench/``; lines are counted as ``wc -l`` counts them
(newline characters). The import graph is every ``import`` of every module, deferred ones inside
functions and those under ``TYPE_CHECKING`` included (the AST is walked); a circle is a strongly
connected component of more than one node, among modules and among rooms. A deferred import is an
import statement inside a function (it runs when the function is called, not when the module is
imported); a lazy face is a module-level ``__getattr__``. The graph and its circles are read by
tests/house_graph.py, the code tests/test_house.py checks them with.

    python bench/bench_house.py --root /path/to/a/checkout --out bench/results/house_before.json
    python bench/bench_house.py --out bench/results/house_after.json   # this checkout

Writes the JSON given by --out, with provenance (the commit of this script's tree) and
``measured`` (the commit and dirty flag of the tree measured).
"""

from __future__ import annotations

import argparse
import ast
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parents[1]
FUNCTIONS = (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)
# the one import-graph reader, shared with tests/test_house.py
sys.path.append(str(HERE / "tests"))
from house_graph import circles, import_graph, package_graph  # noqa: E402


def wc_lines(path: Path) -> int:
    return path.read_bytes().count(b"\n")


def room(path: Path, pkg: Path) -> str:
    """The room of a file under ``pkg``: its top-level package, or ``base``."""
    rel = path.relative_to(pkg).parts
    return rel[0] if len(rel) > 1 else "base"


def deferred_imports(tree: ast.AST) -> int:
    """Import statements inside a function (at any depth)."""
    n, todo = 0, [(tree, False)]
    while todo:
        node, in_function = todo.pop()
        for child in ast.iter_child_nodes(node):
            n += in_function and isinstance(child, (ast.Import, ast.ImportFrom))
            todo.append((child, in_function or isinstance(child, FUNCTIONS)))
    return n


def lazy_face(tree: ast.Module) -> bool:
    return any(isinstance(n, ast.FunctionDef) and n.name == "__getattr__" for n in tree.body)


def size(root: Path) -> dict:
    pkg = root / "src" / "vinet_lightning"
    rooms: dict[str, dict[str, int]] = {}
    deferred: dict[str, int] = {}
    faces, clis = [], {}
    for path in sorted(pkg.rglob("*.py")):
        r = room(path, pkg)
        rooms.setdefault(r, {"files": 0, "lines": 0})
        rooms[r]["files"] += 1
        rooms[r]["lines"] += wc_lines(path)
        tree = ast.parse(path.read_text("utf-8"), str(path))
        deferred[r] = deferred.get(r, 0) + deferred_imports(tree)
        rel = path.relative_to(root).as_posix()
        if lazy_face(tree):
            faces.append(rel)
        if path.name == "__main__.py":
            clis[rel] = wc_lines(path)
    bench = sorted((root / "bench").glob("*.py"))
    rooms["bench"] = {"files": len(bench), "lines": sum(wc_lines(p) for p in bench)}
    tests = sorted((root / "tests").rglob("*.py"))
    graph = import_graph(pkg)
    return {
        "rooms": dict(sorted(rooms.items(), key=lambda kv: -kv[1]["lines"])),
        "src_lines": sum(v["lines"] for k, v in rooms.items() if k != "bench"),
        "bench": rooms["bench"],
        "tests": {"files": len(tests), "lines": sum(wc_lines(p) for p in tests)},
        "module_circles": circles(graph),
        "package_circles": circles(package_graph(graph)),
        "deferred_imports": sum(deferred.values()),
        "deferred_imports_per_room": dict(sorted(deferred.items(), key=lambda kv: -kv[1])),
        "lazy_getattr_faces": faces,
        "cli_lines": clis,
    }


def main() -> int:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--root", type=Path, default=HERE, help="the checkout to measure")
    ap.add_argument("--out", type=Path, required=True, help="the result JSON")
    args = ap.parse_args()
    root = args.root.resolve()
    if not (root / "src" / "vinet_lightning").is_dir():
        raise SystemExit(f"--root {root}: no src/vinet_lightning there (give a checkout's root)")

    from vinet_lightning.provenance import git_state, write_result

    res = size(root)
    write_result(args.out, res, args=args, measured={"root": str(root), **git_state(root)})
    print(
        f"src {res['src_lines']} lines, bench {res['bench']['lines']} lines in "
        f"{res['bench']['files']} files; circles: {len(res['module_circles'])} module, "
        f"{len(res['package_circles'])} package; deferred imports {res['deferred_imports']}; "
        f"lazy faces {len(res['lazy_getattr_faces'])}; CLIs {res['cli_lines']}"
    )
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
