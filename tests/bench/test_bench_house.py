"""bench_house.py sizes a house as written: lines as ``wc -l`` counts them, the import circles
(deferred imports counted), deferred imports, lazy faces and CLI lengths of a small real tree,
and the JSON it writes records the measured tree's commit."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from bench_helpers import BENCH, load_bench

house = load_bench("bench_house")


def _tree(root: Path) -> Path:
    pkg = root / "src" / "vinet_lightning"
    files = {
        "__init__.py": "",
        "config.py": "import os\n",
        "a/__init__.py": "def __getattr__(name):\n    raise AttributeError(name)\n",
        "a/x.py": "from vinet_lightning.a import y\n\n\ndef f():\n    import json\n    return json\n",
        "a/y.py": "def g():\n    from vinet_lightning.a import x\n\n    return x\n",
        "a/__main__.py": "import sys\n\nsys.exit(0)\n",
        "b/__init__.py": "",
        "b/z.py": "from vinet_lightning.config import os\n\nh = lambda: __import__('os')\n",
    }
    for rel, text in files.items():
        (pkg / rel).parent.mkdir(parents=True, exist_ok=True)
        (pkg / rel).write_text(text)
    (root / "bench").mkdir()
    (root / "bench" / "bench_one.py").write_text("print(1)\nprint(2)\n")
    (root / "tests").mkdir()
    return root


def test_sizes_a_small_tree(tmp_path):
    root = _tree(tmp_path)
    res = house.size(root)
    wc = subprocess.run(
        ["wc", "-l", *map(str, sorted((root / "src/vinet_lightning/a").glob("*.py")))],
        capture_output=True,
        text=True,
        check=True,
    )
    assert res["rooms"]["a"] == {"files": 4, "lines": int(wc.stdout.split()[-2])}
    assert res["rooms"]["base"] == {"files": 2, "lines": 1}
    assert res["bench"] == {"files": 1, "lines": 2}
    # x imports y at the top, y imports x in a function: one module circle, no package circle
    assert res["module_circles"] == [["vinet_lightning.a.x", "vinet_lightning.a.y"]]
    assert res["package_circles"] == []
    assert res["deferred_imports"] == 2  # json in f, x in g (b/z's lambda uses no import)
    assert res["deferred_imports_per_room"] == {"a": 2, "b": 0, "base": 0}
    assert res["lazy_getattr_faces"] == ["src/vinet_lightning/a/__init__.py"]
    assert res["cli_lines"] == {"src/vinet_lightning/a/__main__.py": 3}


def test_a_package_circle_is_found():
    graph = {"vinet_lightning.a.x": {"vinet_lightning.b.z"}, "vinet_lightning.b.z": set()}
    graph["vinet_lightning.b.w"] = {"vinet_lightning.a"}
    graph["vinet_lightning.a"] = set()
    assert house.circles(house.package_graph(graph)) == [["vinet_lightning.a", "vinet_lightning.b"]]


def test_writes_json_with_the_measured_commit(tmp_path):
    root = _tree(tmp_path / "tree")
    git = ["git", "-C", str(root), "-c", "user.name=t", "-c", "user.email=t@example.com"]
    subprocess.run([*git, "init", "-q"], check=True)
    subprocess.run([*git, "add", "."], check=True)
    subprocess.run([*git, "commit", "-q", "-m", "tree"], check=True)
    commit = subprocess.run([*git, "rev-parse", "HEAD"], capture_output=True, text=True).stdout
    out = tmp_path / "house.json"
    subprocess.run(
        [sys.executable, str(BENCH / "bench_house.py"), "--root", str(root), "--out", str(out)],
        check=True,
        capture_output=True,
    )
    res = json.loads(out.read_text())
    assert res["provenance"]["measured"]["commit"] == commit.strip()
    assert res["provenance"]["measured"]["dirty"] is False
    assert res["module_circles"] == [["vinet_lightning.a.x", "vinet_lightning.a.y"]]
