"""The BorealTC importer on CSVs cut from the dataset (tests/logs/fixtures/borealtc: first 6 s of
run 00 of each terrain), its errors on malformed CSVs, the logs read back through the datamodule
with 6 / 8 / 10 channels, and a one-fold smoke run of conf/experiment/borealtc.yaml."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from vinet_lightning.config import conf_path
from vinet_lightning.errors import ConfigError, UserError

FIXTURES = Path(__file__).parent / "fixtures" / "borealtc"
TERRAINS = ("ASPHALT", "FLOORING", "ICE", "SANDY_LOAM", "SNOW")


@pytest.fixture
def workdir(tmp_path, monkeypatch):
    """cwd = tmp_path, so registry/ (sqlite MLflow store + artifacts) and runs/ land there."""
    monkeypatch.chdir(tmp_path)
    monkeypatch.delenv("MLFLOW_TRACKING_URI", raising=False)
    monkeypatch.setenv("JSONARGPARSE_DEPRECATION_WARNINGS", "off")
    return tmp_path


@pytest.fixture
def mlflow_client(workdir):
    """A client on the working directory's ``sqlite:///registry/mlflow.db``."""
    import mlflow

    return mlflow.MlflowClient(tracking_uri=f"sqlite:///{workdir / 'registry/mlflow.db'}")


def _copy(tmp_path: Path) -> Path:
    src = tmp_path / "src"
    shutil.copytree(FIXTURES, src, ignore=shutil.ignore_patterns("*.md"))
    return src


@pytest.fixture(scope="module")
def imported(tmp_path_factory):
    """The fixture dataset imported as one log per run, and (runs doubled) in 2.9 s partitions."""
    from vinet_lightning.logs.importers.borealtc import import_borealtc

    root = tmp_path_factory.mktemp("btc")
    runs = import_borealtc(FIXTURES, root / "runs", progress=False)
    # for the folds: each run twice (as 00 and 01), in 2.9 s partitions: 4 logs per terrain
    src = _copy(root)
    for t in TERRAINS:
        for kind in ("imu", "pro"):
            shutil.copy(src / t / f"{kind}_00.csv", src / t / f"{kind}_01.csv")
    parts = import_borealtc(src, root / "parts", partition_s=2.9, progress=False)
    return root, runs, parts


def test_import_writes_one_ros2_log_per_run(imported):
    from vinet_lightning.logs.importers.borealtc import IMU_COLUMNS, read_csv_columns
    from vinet_lightning.logs.streams import load_streams

    root, runs, _ = imported
    assert (
        runs.runs == 5 and len(runs.written) == 5 and runs.per_terrain == dict.fromkeys(TERRAINS, 1)
    )
    log = root / "runs" / "ICE" / "ICE_00.mcap"
    st = load_streams(log, "borealtc", require=("imu", "odom", "pwm"))
    csv = read_csv_columns(FIXTURES / "ICE" / "imu_00.csv", IMU_COLUMNS)
    assert len(st.imu) == len(csv["time"])
    # Streams' IMU columns are t, ax, ay, az, wx, wy, wz: each from its named CSV column
    for k, c in enumerate(("time", "ax", "ay", "az", "wx", "wy", "wz")):
        np.testing.assert_allclose(st.imu[:, k], csv[c], atol=1e-9)
    # pwm stream = the topic map's four fields: velL, velR, curL, curR
    pro = np.loadtxt(FIXTURES / "ICE" / "pro_00.csv", delimiter=",", skiprows=1)
    np.testing.assert_allclose(st.pwm[:, 1:], pro[:, [3, 4, 1, 2]], atol=1e-9)
    np.testing.assert_allclose(st.odom[:, 4], 0.5 * (pro[:, 3] + pro[:, 4]), atol=1e-9)
    meta = st.metadata["borealtc"]
    assert meta["terrain"] == "ICE" and meta["run"] == "ICE_00"
    assert abs(float(meta["imu_rate_hz"]) - 100.0) < 0.5  # from the time column
    assert st.semantic().source == "metadata:borealtc"


def test_rates_come_from_the_time_column_and_columns_from_the_header(tmp_path):
    """Another dataset in this layout: columns in another order, IMU at 50 Hz."""
    from vinet_lightning.logs.importers.borealtc import import_borealtc
    from vinet_lightning.logs.streams import load_streams

    src = tmp_path / "src" / "SNOW"
    src.mkdir(parents=True)
    lines = (FIXTURES / "SNOW" / "imu_00.csv").read_text().splitlines()
    head = lines[0].split(",")
    order = [head.index(c) for c in ("az", "time", "wx", "ay", "wz", "ax", "wy")]
    rows = [",".join(x.split(",")[i] for i in order) for x in lines[1::2]]  # every 2nd: 50 Hz
    (src / "imu_00.csv").write_text(
        "az,time,wx,ay,wz,ax,wy,extra\n" + "\n".join(r + ",0" for r in rows) + "\n"
    )
    shutil.copy(FIXTURES / "SNOW" / "pro_00.csv", src / "pro_00.csv")
    import_borealtc(tmp_path / "src", tmp_path / "out", progress=False)
    st = load_streams(tmp_path / "out" / "SNOW" / "SNOW_00.mcap", "borealtc")
    assert abs(float(st.metadata["borealtc"]["imu_rate_hz"]) - 50.0) < 0.5
    first = lines[1].split(",")
    assert st.imu[0, 1] == pytest.approx(float(first[head.index("ax")]))
    assert st.imu[0, 6] == pytest.approx(float(first[head.index("wz")]))


def test_import_resumes_and_force_rewrites(tmp_path, capsys):
    from vinet_lightning.data.__main__ import main

    out = tmp_path / "out"
    assert main(["import", "borealtc", str(FIXTURES), str(out), "--quiet"]) == 0
    log = out / "SNOW" / "SNOW_00.mcap"
    mtime = log.stat().st_mtime_ns
    assert main(["import", "borealtc", str(FIXTURES), str(out), "--quiet"]) == 0
    assert "wrote 0 logs, skipped 5" in capsys.readouterr().out and log.stat().st_mtime_ns == mtime
    assert main(["import", "borealtc", str(FIXTURES), str(out), "--quiet", "--force"]) == 0
    assert "wrote 5 logs" in capsys.readouterr().out
    assert not list(out.rglob(".*.tmp-*"))  # atomic writes leave nothing behind


def _break(src: Path, name: str, fn) -> Path:
    path = src / "ASPHALT" / name
    lines = path.read_text().splitlines()
    path.write_text("\n".join(fn(lines)) + "\n")
    return path


@pytest.mark.parametrize(
    ("name", "fn", "match"),
    [
        (
            "imu_00.csv",
            lambda ls: [ls[0].replace(",az", "")] + [x.rsplit(",", 1)[0] for x in ls[1:]],
            r"imu_00\.csv:1: missing column\(s\) az",
        ),
        (
            "pro_00.csv",
            lambda ls: [*ls[:5], ls[5].replace(ls[5].split(",")[3], "fast"), *ls[6:]],
            r"pro_00\.csv:6: column velL: 'fast' is not a finite number",
        ),
        (
            "imu_00.csv",
            lambda ls: [*ls[:10], ls[11], ls[10], *ls[12:]],
            r"imu_00\.csv:12: time goes backwards",
        ),
        (
            "imu_00.csv",
            lambda ls: [*ls[:7], ls[7].replace(ls[7].split(",")[2], "nan"), *ls[8:]],
            r"imu_00\.csv:8: column wy: 'nan' is not a finite number",
        ),
        (
            "pro_00.csv",
            lambda ls: [*ls[:3], "0.5,1.0", *ls[4:]],
            r"pro_00\.csv:4: 2 field\(s\), the header has 5",
        ),
        ("imu_00.csv", lambda ls: ls[:1], r"imu_00\.csv: a header but no data rows"),
    ],
)
def test_malformed_csv_is_one_error_naming_file_and_line(tmp_path, name, fn, match):
    from vinet_lightning.logs.importers.borealtc import import_borealtc

    src = _copy(tmp_path)
    _break(src, name, fn)
    with pytest.raises(UserError, match=match):
        import_borealtc(src, tmp_path / "out", progress=False)
    assert not (tmp_path / "out" / "ASPHALT" / "ASPHALT_00.mcap").exists()


def test_imu_without_its_pro_and_cli_exit(tmp_path, capsys):
    from vinet_lightning.data.__main__ import main

    src = _copy(tmp_path)
    (src / "ICE" / "pro_00.csv").unlink()
    with pytest.raises(SystemExit) as exc:
        main(["import", "borealtc", str(src), str(tmp_path / "out"), "--quiet"])
    assert exc.value.code != 0
    err = capsys.readouterr().err
    assert "ICE/imu_00.csv: no pro_00.csv beside it" in err and "Traceback" not in err
    assert not (tmp_path / "out").exists()


def _datamodule(sources: Path, tmp_path: Path, prep: str = "borealtc_vinet.yaml", **kwargs):
    """A VINetDataModule on imported BorealTC logs: IMU only, the borealtc terrains and topic map,
    conf/data/<prep>, its cache in tmp_path, no worker processes; ``kwargs``: split, channels..."""
    from vinet_lightning.data import VINetDataModule

    return VINetDataModule(
        str(sources),
        terrains="borealtc",
        topics="borealtc",
        prep_config=str(conf_path("data", prep)),
        modality="imu",
        cache_dir=str(tmp_path / "cache"),
        num_workers=0,
        prepare_workers=1,
        **kwargs,
    )


def test_datamodule_reads_the_logs_with_6_8_10_channels(imported, tmp_path):
    root = imported[0]
    shapes = {}
    for c in (6, 8, 10):
        dm = _datamodule(
            root / "runs",
            tmp_path,
            split="all_known",
            imu_channels=c,
            block_s=2.0,
            guard_s=0.0,
            batch_size=16,
        )
        dm.setup("fit")
        assert dm.class_names == list(TERRAINS)
        batch = next(iter(dm.train_dataloader()))
        shapes[c] = tuple(batch["imu"].shape[1:])
        assert np.isfinite(batch["imu"].numpy()).all() and len(dm.imu_mean) == c
    assert shapes == {6: (60, 6), 8: (60, 8), 10: (60, 10)}
    dm = _datamodule(root / "runs", tmp_path, split="all_known", imu_channels=12)
    with pytest.raises(ConfigError, match="imu_channels: 12, but the cache holds 10 channels"):
        dm.setup("fit")


def test_partitions_give_windows_inside_them(imported, tmp_path):
    root, _, parts = imported
    assert len(parts.written) == 20  # floor(5.99 s / 2.9 s) = 2 partitions per run
    dm = _datamodule(
        root / "parts",
        tmp_path,
        "borealtc.yaml",
        split="by_log",
        imu_channels=10,
        folds=2,
        fold=0,
        val_fraction=0.0,
    )
    dm.setup("fit")
    for e in dm.entries:
        idx = np.load(e.dir / "index.npy")
        k = int(e.log.stem.rsplit("_p", 1)[1])
        # camera-less logs: 170-sample windows (1.69 s) ending at t, inside [2.9 k, 2.9 (k + 1))
        lo, hi = 2.9 * k, 2.9 * (k + 1)
        assert len(idx) and (idx["t"] - 1.69 >= lo - 1e-9).all() and (idx["t"] < hi).all()
    summary = dm.summary()
    assert set(summary["train"]) == set(TERRAINS) == set(summary["test"])


def test_one_fold_smoke_run_of_the_experiment(imported, workdir, mlflow_client):
    from vinet_lightning.__main__ import main

    root = imported[0]
    args = [
        "--config",
        str(conf_path("experiment", "borealtc.yaml")),
        "--trainer.max_epochs",
        "1",
        "--trainer.enable_progress_bar",
        "false",
        "--data.init_args.sources",
        str(root / "parts"),
        "--data.init_args.prep_config",
        str(conf_path("data", "borealtc.yaml")),
        "--data.init_args.cache_dir",
        str(workdir / "cache"),
        "--data.init_args.folds",
        "2",
        "--data.init_args.val_fraction",
        "0.3",
        "--data.init_args.prepare_workers",
        "1",
        "--data.init_args.batch_size",
        "16",
        "--trainer.default_root_dir",
        str(workdir / "runs"),
    ]
    main(["fit", *args])
    best = workdir / "runs" / "checkpoints" / "best.ckpt"
    main(["test", *args, "--ckpt_path", str(best)])
    res = json.loads((workdir / "runs" / "figures" / "test_results.json").read_text())
    assert res["class_names"] == list(TERRAINS) and 0.0 <= res["acc"] <= 1.0
    (run,) = mlflow_client.search_runs(
        [mlflow_client.get_experiment_by_name("borealtc").experiment_id]
    )
    assert "test/acc" in run.data.metrics
