"""eq. (1) navigation labels: simulator runs and tracking logs → a table the datamodule loads."""

from __future__ import annotations

import pytest

from vinet_lightning.control.reference import ReferenceSpec, make_reference
from vinet_lightning.data.labels import load_label_table
from vinet_lightning.errors import LogError, UserError
from vinet_lightning.nav.__main__ import main
from vinet_lightning.nav.driver import TrackingDriver
from vinet_lightning.nav.label import label_from_logs, label_terrains, write_label_table
from vinet_lightning.terrains import default_catalog

KNOWN_TERRAINS = default_catalog().known  # the default catalog's controlled terrains

LANE = {"lane": ReferenceSpec("lane_change", length=3.0, offset=0.4)}


@pytest.fixture(scope="module")
def green(controllers):
    return label_terrains(controllers, LANE, ["green_carpet"], seeds=[0])


def test_tiny_label_table_is_accepted_by_the_datamodule_loader(green, tmp_path):
    ev = green.evidence["green_carpet"]
    assert set(ev) == {"black_carpet", "mulch"}
    # green carpet behaves like black carpet: its controller must track it clearly better
    assert ev["black_carpet"].overall < 0.7 * ev["mulch"].overall
    assert green.labels == {"green_carpet": "black_carpet"}
    path = write_label_table(tmp_path / "sim_eq1.yaml", green)
    table = load_label_table(path)
    assert table.classes == list(KNOWN_TERRAINS)
    assert table.labels["green_carpet"] == "black_carpet" and table.nav_index("green_carpet") == 0
    assert all(table.labels[k] == k for k in KNOWN_TERRAINS)
    assert table.evidence["green_carpet"]["mulch"]["overall"] == pytest.approx(
        ev["mulch"].overall, abs=1e-6
    )
    with pytest.raises(UserError, match="--force"):
        write_label_table(path, green)
    write_label_table(path, green, force=True)


def test_label_cli_writes_table_and_prints_paper_comparison(bundles, tmp_path, capsys):
    out = tmp_path / "t.yaml"
    argv = [
        "label",
        "--controllers",
        str(bundles),
        "--terrains",
        "green_carpet",
        "--references",
        "lane_change",
        "--out",
        str(out),
        "--quiet",
    ]
    assert main(argv) == 0
    text = capsys.readouterr().out
    assert "agreement with the paper's mapping (unknown terrains): 1/1" in text
    assert load_label_table(out).labels["green_carpet"] == "black_carpet"
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2 and "exists" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(
            [
                "label",
                "--controllers",
                str(bundles),
                "--references",
                "nope",
                "--out",
                str(tmp_path / "x.yaml"),
            ]
        )
    assert "unknown nope" in capsys.readouterr().err


def test_labels_from_tracking_logs_match_the_simulator(controllers, green, tmp_path):
    from vinet_lightning.sim.recorder import record

    ref = make_reference(LANE["lane"], "lane")
    logs = []
    for ctl in controllers:
        drv = TrackingDriver(controllers, ref, fixed=ctl)
        res = record(
            "field_green_carpet",
            tmp_path / f"{ctl}.mcap",
            ref.duration + 1.0,
            seed=0,
            driver=drv,
            camera=False,
            imu=False,
            start_pose=ref.start_pose(),
        )
        logs.append(res.path)
    from_logs = label_from_logs(logs)
    assert from_logs.labels == green.labels
    out = tmp_path / "from_logs.yaml"
    assert main(["label", "--logs", str(tmp_path), "--out", str(out), "--quiet"]) == 0
    table = load_label_table(out)
    assert table.labels["green_carpet"] == "black_carpet" and "logs" in table.source
    for ctl, e in from_logs.evidence["green_carpet"].items():
        sim = green.evidence["green_carpet"][ctl].overall
        assert e.overall == pytest.approx(sim, rel=0.3, abs=0.004)


def test_log_without_a_named_controller_is_one_clear_error(tmp_path):
    from vinet_lightning.sim.recorder import record

    res = record(
        "field_green_carpet",
        tmp_path / "pp.mcap",
        3.0,
        seed=0,
        driver="track:line",
        camera=False,
        imu=False,
    )
    with pytest.raises(LogError, match=r"pp\.mcap: cannot tell which controller"):
        label_from_logs([res.path])
