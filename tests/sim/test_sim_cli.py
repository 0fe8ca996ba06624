"""The command line: `record`, `dataset --profile test` (serial and parallel), `summary`, `list`,
`--help`, user errors and --force."""

from __future__ import annotations

import contextlib
import io
import json
import subprocess
import sys
from pathlib import Path

import pytest
from mcap.reader import make_reader

from vinet_lightning.sim.__main__ import main
from vinet_lightning.sim.summary import summarize_log


def _cli(*args: str, timeout: float = 120, **kw) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "vinet_lightning.sim", *args],
        capture_output=True,
        text=True,
        timeout=timeout,
        **kw,
    )


def _raw(path: Path) -> list:
    with path.open("rb") as fh:
        return [(c.topic, m.log_time, bytes(m.data)) for _, c, m in make_reader(fh).iter_messages()]


def _user_error(capsys, argv: list[str]) -> str:
    """Run main(argv) expecting a user error: exit 2, one `error: ...` line, no traceback."""
    with pytest.raises(SystemExit) as e:
        main(argv)
    assert e.value.code == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: ") and "\n" not in err and "Traceback" not in err, err
    return err


def test_help_explains_commands_and_options():
    top = _cli("--help")
    assert top.returncode == 0
    for word in (
        "record",
        "dataset",
        "summary",
        "list",
        "examples:",
        "field_<terrain>",
        "same seed -> same messages",
    ):
        assert word in top.stdout, word
    rec = _cli("record", "--help")
    assert rec.returncode == 0
    for word in (
        "--world",
        "--duration",
        "--seed",
        "--driver",
        "--out",
        "--no-camera",
        "--force",
        "excite",
        "track:",
    ):
        assert word in rec.stdout, word
    ds = _cli("dataset", "--help")
    assert ds.returncode == 0 and "--profile" in ds.stdout and "paper-sized" in ds.stdout


def test_record_writes_a_log_and_refuses_to_overwrite(tmp_path, capsys):
    out = tmp_path / "g.mcap"
    argv = [
        "record",
        "--world",
        "grass",
        "--duration",
        "1",
        "--seed",
        "2",
        "--no-camera",
        "--out",
        str(out),
        "--quiet",
    ]
    assert main(argv) == 0
    stdout = capsys.readouterr().out
    assert f"wrote {out}" in stdout and "/cmd_pwm 21" in stdout and "/imu/data 201" in stdout
    first = _raw(out)
    err = _user_error(capsys, argv)
    assert str(out) in err and "--force" in err
    assert _raw(out) == first
    assert main([*argv[:-1], "--seed", "3", "--force", "--quiet"]) == 0
    assert _raw(out) != first


def test_record_user_errors_exit_2_with_one_line(tmp_path, capsys):
    base = ["--duration", "1", "--out", str(tmp_path / "x.mcap"), "--quiet"]
    err = _user_error(capsys, ["record", "--world", "lava", *base])
    assert "unknown world 'lava'" in err and "valid worlds:" in err and "transition" in err
    err = _user_error(capsys, ["record", "--world", "grass", "--driver", "fly", *base])
    assert "valid drivers:" in err
    err = _user_error(
        capsys,
        ["record", "--world", "grass", "--duration", "-3", "--out", str(tmp_path / "x.mcap")],
    )
    assert "--duration" in err
    err = _user_error(capsys, ["dataset", "--profile", "huge", "--out", str(tmp_path / "d")])
    assert "valid profiles:" in err
    err = _user_error(
        capsys, ["dataset", "--profile", "test", "--workers", "0", "--out", str(tmp_path / "d")]
    )
    assert "--workers" in err
    assert list(tmp_path.iterdir()) == []


def test_list_and_summary(tmp_path, capsys):
    assert main(["list"]) == 0
    out = capsys.readouterr().out
    assert "artificial_grass" in out and "transition" in out and "excite" in out
    assert "default" in out and "test" in out
    log = tmp_path / "m.mcap"
    main(
        [
            "record",
            "--world",
            "mulch",
            "--duration",
            "1",
            "--no-camera",
            "--out",
            str(log),
            "--quiet",
        ]
    )
    capsys.readouterr()
    assert main(["summary", str(log)]) == 0
    out = capsys.readouterr().out
    assert "m.mcap" in out and "mulch" in out and "/cmd_pwm 21" in out
    _user_error(capsys, ["summary", str(tmp_path / "nothing")])


@pytest.fixture(scope="module")
def serial_dataset(tmp_path_factory):
    """`dataset --profile test` (serial, in-process): the folder and what it printed."""
    root = tmp_path_factory.mktemp("dataset")
    out = root / "ds"
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        assert main(["dataset", "--profile", "test", "--out", str(out), "--quiet"]) == 0
    return out, buf.getvalue()


def test_dataset_test_profile_and_force(serial_dataset, capsys):
    out, printed = serial_dataset
    manifest = json.loads((out / "dataset.json").read_text())
    paths = [e["path"] for e in manifest["logs"]]
    assert paths == [
        "perception/field_concrete_s0000.mcap",
        "perception/field_mulch_s0001.mcap",
        "excitation/field_grass_s0002.mcap",
    ]
    for e in manifest["logs"]:
        assert (out / e["path"]).is_file()
        assert summarize_log(out / e["path"])["meta"]["seed"] == str(e["seed"])
    assert manifest["logs"][0]["frames"] == 11 and manifest["logs"][2]["frames"] == 0
    assert "perception: 2 logs" in printed and "excitation: 1 logs" in printed
    assert sorted(p.name for p in out.parent.iterdir()) == ["ds"]  # no temporary folder left
    err = _user_error(capsys, ["dataset", "--profile", "test", "--out", str(out)])
    assert "--force" in err


def test_dataset_in_parallel_equals_serial(serial_dataset, tmp_path):
    """Spawned worker processes write exactly the logs a serial run writes (and do not hang:
    the CLI runs in a subprocess with a timeout)."""
    serial, _ = serial_dataset
    parallel = tmp_path / "parallel"
    run = _cli(
        "dataset",
        "--profile",
        "test",
        "--workers",
        "2",
        "--quiet",
        "--out",
        str(parallel),
        timeout=300,
    )
    assert run.returncode == 0, run.stderr
    a = json.loads((serial / "dataset.json").read_text())
    assert json.loads((parallel / "dataset.json").read_text()) == a
    for e in a["logs"]:
        assert _raw(serial / e["path"]) == _raw(parallel / e["path"])
