"""The benches behind the docs' sizes and times: dataset size (recorded and planned,
docs/simulator.md), gp.pt per variance option and one uncached NMPC compile (docs/deploy.md), a
test file's duration (docs/runtime.md). Real parts only: a recorded simulator dataset, a fitted
GP, the C compiler, a pytest subprocess."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
from bench_helpers import load_bench

ROOT = Path(__file__).resolve().parents[2]


_bench = load_bench


@pytest.fixture(scope="module")
def test_dataset(tmp_path_factory):
    from vinet_lightning.sim.dataset import record_dataset

    out = tmp_path_factory.mktemp("ds") / "test"
    record_dataset("test", out, workers=1, progress=False)
    return out


def test_dataset_size_counts_what_was_recorded_and_its_plan_agrees(test_dataset, tmp_path):
    bench = _bench("bench_dataset_size")
    out = tmp_path / "size.json"
    assert bench.main(["--dataset", str(test_dataset), "--profile", "test", "--out", str(out)]) == 0
    res = json.loads(out.read_text())
    rec = res["recorded"][str(test_dataset)]
    man = json.loads((test_dataset / "dataset.json").read_text())
    assert rec["frames"] == sum(lg["frames"] for lg in man["logs"]) > 0
    assert rec["by_kind"]["excitation"]["frames"] == 0  # camera: false
    assert rec["bytes"] == sum(p.stat().st_size for p in test_dataset.rglob("*.mcap"))
    assert rec["plan_matches"] is True and rec["plan_frames"] == rec["frames"]
    assert res["planned"]["test"]["frames"] == rec["frames"]
    assert res["provenance"]["data"]["path"].endswith("dataset.json")

    # a recording that is not what the plan says is reported, not hidden
    bad = tmp_path / "bad"
    shutil.copytree(test_dataset, bad)
    man["logs"][0]["frames"] -= 1
    (bad / "dataset.json").write_text(json.dumps(man))
    assert bench.main(["--dataset", str(bad), "--out", str(out)]) == 0
    assert json.loads(out.read_text())["recorded"][str(bad)]["plan_matches"] is False


def test_dataset_size_refuses_a_folder_without_a_manifest(tmp_path, capsys):
    bench = _bench("bench_dataset_size")
    out = tmp_path / "size.json"
    assert bench.main(["--dataset", str(tmp_path), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert str(tmp_path / "dataset.json") in err and "sim dataset --out" in err
    assert not out.exists()


def _fit_controller_gp(directory: Path, n: int = 300) -> Path:
    from vinet_lightning.control.gp import GPSettings
    from vinet_lightning.control.terrain_gp import TerrainGP

    rng = np.random.default_rng(3)
    u = np.stack([rng.uniform(-0.5, 0.5, n), rng.uniform(-1.5, 1.5, n)], 1)
    pwm = np.stack([np.tanh(2 * u[:, 0] - 0.4 * u[:, 1]), np.tanh(2 * u[:, 0] + 0.4 * u[:, 1])], 1)
    pwm += 0.03 * rng.normal(size=pwm.shape)
    gp = TerrainGP.fit("mulch", u, pwm, GPSettings(restarts=0, hyperopt_points=200))
    return gp.save(directory / "mulch")


def test_gp_export_sizes_and_errors_per_variance_option(tmp_path, capsys):
    import torch

    torch.set_num_threads(1)
    ctl = tmp_path / "controllers"
    _fit_controller_gp(ctl, n=300)
    bench = _bench("bench_gp_export")
    out = tmp_path / "gp.json"
    argv = ["--controllers", str(ctl), "--terrains", "mulch", "--ranks", "128", "2"]
    assert bench.main([*argv, "--out", str(out)]) == 0
    res = json.loads(out.read_text())
    (row,) = res["controllers"]
    assert row["terrain"] == "mulch" and row["pairs"] == 300
    opts = {o["option"]: o for o in row["options"]}
    assert list(opts) == ["none", "float32", "lowrank-128", "lowrank-2"]
    none, exact = opts["none"], opts["float32"]
    assert none["dtype"] == exact["dtype"] == "float32"
    # the exact variance holds two n x n float32 Cholesky factors; the mean only two n-vectors
    assert exact["bytes"] > 2 * 300 * 300 * 4 > 20 * none["bytes"]
    assert none["mean_max_abs_diff"] <= none["mean_tolerance"] == 1e-4
    assert exact["variance_max_rel_diff"] <= exact["variance_tolerance_rel"]
    assert opts["lowrank-128"]["rank"] == 128 and "bytes" in opts["lowrank-128"]
    low = opts["lowrank-2"]  # rank 2 cannot hold this GP's variance: refused, with its figure
    assert "bytes" not in low and "use a larger rank" in low["refused"]
    assert low["variance_max_rel_diff"] > low["variance_tolerance_rel"]
    assert row["controller_files_bytes"]["gp.npz"] == (ctl / "mulch" / "gp.npz").stat().st_size
    assert res["provenance"]["args"]["terrains"] == ["mulch"]

    assert bench.main(["--controllers", str(ctl), "--terrains", "soil", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert f"{ctl / 'soil'}: no such controller" in err and "holds mulch" in err


def test_nmpc_compile_times_an_uncached_compile(tmp_path, capsys):
    import dataclasses

    from vinet_lightning.control.nmpc import NMPCSettings
    from vinet_lightning.control.nmpc_compiled import find_compiler

    if find_compiler() is None:
        pytest.skip("no C compiler here")
    ctl = tmp_path / "controllers" / "mulch"
    ctl.mkdir(parents=True)
    settings = dataclasses.asdict(NMPCSettings(horizon=5, max_iter=5))
    (ctl / "nmpc.json").write_text(json.dumps(settings))
    bench = _bench("bench_nmpc_compile")
    out = tmp_path / "nmpc.json"
    argv = ["--controllers", str(ctl.parent), "--terrain", "mulch", "--out", str(out)]
    assert bench.main(argv) == 0
    res = json.loads(out.read_text())
    (run,) = res["runs"]
    assert run["compiler_cpu_s"] > 0 and run["wall_s"] >= run["generate_cpu_s"] * 0.5
    assert run["source_bytes"] > 10_000 and run["library_bytes"] > 10_000
    assert res["settings"]["structure"][0] == 5  # horizon, from the file
    assert res["provenance"]["data"]["path"] == str(ctl / "nmpc.json")

    assert (
        bench.main(["--controllers", str(ctl.parent), "--terrain", "soil", "--out", str(out)]) == 2
    )
    assert str(ctl.parent / "soil" / "nmpc.json") in capsys.readouterr().err


def test_test_duration_records_each_test_and_a_failure(tmp_path):
    tests = tmp_path / "test_tiny.py"
    tests.write_text(
        "import time\n\n"
        "def test_waits():\n    time.sleep(0.3)\n\n"
        "def test_fails():\n    assert 1 == 2\n"
    )
    bench = _bench("bench_test_duration")
    out = tmp_path / "dur.json"
    assert bench.main([str(tests), "--out", str(out)]) == 1  # a failing test: exit 1
    res = json.loads(out.read_text())
    rows = {r["test"].split("::")[-1]: r for r in res["tests"]}
    assert rows["test_waits"]["outcome"] == "passed" and rows["test_waits"]["seconds"] >= 0.3
    assert rows["test_fails"]["outcome"] == "failed"
    assert res["passed"] == 1 and res["not_passed"][0].endswith("test_fails")
    assert res["wall_s"] >= 0.3 and res["cpu_s"] > 0 and res["returncode"] == 1
    assert res["provenance"]["data"]["sha256"]  # the test file's hash


def test_test_duration_refuses_a_missing_test_file(tmp_path, capsys):
    bench = _bench("bench_test_duration")
    assert bench.main(["tests/no_such_test.py", "--out", str(tmp_path / "d.json")]) == 2
    assert "no such test file: tests/no_such_test.py" in capsys.readouterr().err
