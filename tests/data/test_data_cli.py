"""`python -m vinet_lightning.data`: prepare prints the summary table, inspect draws the sheet."""

from __future__ import annotations

import json

import pytest

from vinet_lightning.data.__main__ import main
from vinet_lightning.testing.synthetic_logs import SynthLog, write_synthetic_log


@pytest.fixture(scope="module")
def two_logs(tmp_path_factory):
    d = tmp_path_factory.mktemp("cli")
    write_synthetic_log(
        d / "a.mcap", SynthLog(duration_s=6.0, camera_hz=5.0, stripes=[(-1e9, "grass")])
    )
    write_synthetic_log(
        d / "b.mcap",
        SynthLog(duration_s=6.0, camera_hz=5.0, stripes=[(-1e9, "asphalt")], imu_gap_s=(3.0, 3.5)),
    )
    return d


def test_prepare_prints_summary_and_json(two_logs, tmp_path, capsys):
    out = tmp_path / "summary.json"
    assert (
        main(
            [
                "prepare",
                str(two_logs),
                "--cache-dir",
                str(tmp_path / "c"),
                "--workers",
                "1",
                "--json",
                str(out),
            ]
        )
        == 0
    )
    text = capsys.readouterr().out
    assert "2 logs (2 built now)" in text
    assert "terrain" in text and "cls5" in text and "cls11" in text
    assert any(line.startswith("grass") for line in text.splitlines())
    assert any(line.startswith("asphalt") for line in text.splitlines())
    assert "dropped (frames" in text and "imu_gap:" in text
    doc = json.loads(out.read_text())
    assert doc["logs"] == 2 and set(doc["splits"]) == {"cls5", "cls11"}
    assert doc["splits"]["cls5"]["test"] == {"asphalt": doc["splits"]["cls5"]["test"]["asphalt"]}
    assert main(["prepare", str(two_logs), "--cache-dir", str(tmp_path / "c")]) == 0
    assert "2 logs (0 built now)" in capsys.readouterr().out


def test_inspect_describes_and_draws_contact_sheet(two_logs, tmp_path, capsys):
    sheet = tmp_path / "sheet.png"
    assert main(["inspect", str(two_logs / "b.mcap"), "--sheet", str(sheet), "-n", "6"]) == 0
    text = capsys.readouterr().out
    assert "/imu/data" in text and "sensor_msgs/msg/Imu" in text and "200.0" in text
    imu_line = next(line for line in text.splitlines() if "/imu/data" in line)
    assert imu_line.split()[-1] == "1"  # the one gap
    assert sheet.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and sheet.stat().st_size > 10_000


def test_user_error_exits_2(tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["prepare", str(tmp_path / "none*.mcap"), "--cache-dir", str(tmp_path)])
    assert exc.value.code == 2
    assert "no logs found" in capsys.readouterr().err
