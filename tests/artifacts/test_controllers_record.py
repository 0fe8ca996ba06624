"""The controllers record: controllers.json (catalog, classes, tracking, cost matrix) and one
controller's record (NMPC settings, files and their sha256), each written and read back by the
one writer and reader; bad input is one error naming the file and the field."""

from __future__ import annotations

import dataclasses
import json
import math

import pytest

from vinet_lightning.artifacts.controllers import (
    CONTROLLER_FORMAT,
    CONTROLLERS_FORMAT,
    ControllerRecord,
    ControllersRecord,
    CostMatrix,
)
from vinet_lightning.artifacts.nmpc_settings import NMPCSettings
from vinet_lightning.errors import UserError
from vinet_lightning.terrains import default_catalog

TERRAINS = ("grass", "soil")
CONTROLLERS = ("grass", "soil")


def _cost(**over) -> CostMatrix:
    rmse = {"grass": {"grass": 0.031, "soil": 0.052}, "soil": {"grass": 0.047, "soil": 0.029}}
    regret = {"grass": {"grass": 0.0, "soil": 0.021}, "soil": {"grass": 0.018, "soil": 0.0}}
    return CostMatrix(TERRAINS, CONTROLLERS, **{"rmse": rmse, "regret": regret, **over})


def _record(**over) -> ControllersRecord:
    return ControllersRecord(
        catalog=default_catalog().to_dict(),
        terrains=TERRAINS,
        tracking_rmse={"grass": 0.031},
        tracking_measured={"grass": {"source": "simulator", "seeds": [0]}},
        cost=_cost(),
        **over,
    )


def test_controllers_json_round_trips_with_its_cost_matrix(tmp_path):
    rec = _record()
    path = rec.write(tmp_path)
    doc = json.loads(path.read_text())
    assert doc["format"] == CONTROLLERS_FORMAT and doc["cost"]["rmse"]["soil"]["grass"] == 0.047
    assert ControllersRecord.read(tmp_path) == rec
    # without the optional parts: what nav fit writes before any measurement
    bare = ControllersRecord(default_catalog().to_dict(), TERRAINS)
    bare.write(tmp_path)
    assert set(json.loads(path.read_text())) == {"format", "catalog", "terrains"}
    assert ControllersRecord.read(tmp_path) == bare
    assert ControllersRecord.read(tmp_path / "nowhere") is None  # a folder from before it


@pytest.mark.parametrize(
    ("cost", "field"),
    [
        ({"rmse": {"grass": {"grass": math.nan, "soil": 0.05}, "soil": {"grass": 0.04, "soil": 0.03}}},
         "cost.rmse.grass.grass: nan is not finite"),
        ({"regret": {"grass": {"grass": 0.0, "soil": 0.02}}},
         "cost.regret: terrains ['grass'] do not match the matrix's terrains ['grass', 'soil']"),
        ({"rmse": {"grass": {"grass": 0.03}, "soil": {"grass": 0.04, "soil": 0.03}}},
         "cost.rmse.grass: controllers ['grass'] do not match the matrix's controllers"),
    ],
)  # fmt: skip
def test_a_bad_cost_matrix_is_named_with_its_file_and_field(tmp_path, cost, field):
    path = tmp_path / "controllers.json"
    doc = _record().to_dict()
    doc["cost"] = {**doc["cost"], **cost}
    path.write_text(json.dumps(doc))  # JSON's NaN: what a careless writer leaves
    with pytest.raises(UserError) as info:
        ControllersRecord.read(tmp_path)
    assert str(info.value).startswith(f"{path}: {field}"), str(info.value)
    cost = doc["cost"]
    wrong = dataclasses.replace(
        _record(), cost=CostMatrix(TERRAINS, CONTROLLERS, cost["rmse"], cost["regret"])
    )
    with pytest.raises(UserError, match=r"not finite|do not match"):
        wrong.write(tmp_path / "out")


def test_nav_writes_its_tracking_and_costs_through_the_record(tmp_path):
    from vinet_lightning.nav.fit import bundle_catalog, write_cost, write_tracking

    dataclasses.replace(_record(), cost=None).write(tmp_path)
    write_cost(tmp_path, _cost())
    with pytest.raises(UserError, match=r"controllers.json: cost: no controller mulch"):
        write_cost(tmp_path, CostMatrix(("grass",), ("mulch",), {"grass": {"mulch": 0.1}}, {}))
    with pytest.raises(UserError, match=r"controllers.json: cost.rmse.soil.soil: inf is not"):
        bad = {**_cost().rmse, "soil": {"grass": 0.04, "soil": math.inf}}
        write_cost(tmp_path, dataclasses.replace(_cost(), rmse=bad))
    write_tracking(tmp_path, {"soil": 0.0291234567}, {"soil": {"source": "logs"}})
    got = ControllersRecord.read(tmp_path)
    assert got.tracking_rmse == {"grass": 0.031, "soil": 0.029123}
    assert got.tracking_measured["soil"] == {"source": "logs"} and got.cost == _cost()
    assert bundle_catalog(tmp_path).to_dict() == default_catalog().to_dict()
    with pytest.raises(UserError, match="no bundle for mulch"):
        write_tracking(tmp_path, {"mulch": 0.1}, {})


def test_a_controller_record_round_trips_and_its_files_are_checked(tmp_path):
    d = tmp_path / "grass"
    d.mkdir()
    for f in ("gp.json", "gp.npz", "nmpc.casadi"):
        (d / f).write_bytes(f.encode() * 10)
    s = NMPCSettings(horizon=12, rd=(3.0, 1.0))
    rec = ControllerRecord("grass", s, ("nmpc.json", "gp.json", "gp.npz", "nmpc.casadi"))
    written = rec.write(d)
    assert written.files == ("gp.json", "gp.npz", "nmpc.casadi", "nmpc.json")
    assert set(written.sha256) == set(written.files)
    man = json.loads((d / "manifest.json").read_text())
    assert man["format"] == CONTROLLER_FORMAT and "gp_export" not in man
    assert json.loads((d / "nmpc.json").read_text())["rd"] == [3.0, 1.0]
    assert ControllerRecord.read(d, "grass") == written
    assert ControllerRecord.read(d).nmpc == s
    with pytest.raises(UserError, match=r"manifest.json: terrain: the controller is for 'grass'"):
        ControllerRecord.read(d, "soil")
    (d / "gp.npz").write_bytes(b"changed")
    with pytest.raises(UserError, match=r"grass/gp.npz: sha256 \w+… does not match its manifest"):
        ControllerRecord.read(d)
    (d / "gp.npz").unlink()
    with pytest.raises(UserError, match=r"grass/gp.npz: missing"):
        ControllerRecord.read(d)
    dataclasses.replace(written, files=("gp.json", "nmpc.casadi", "nmpc.json")).write(d)
    (d / "nmpc.json").write_text(json.dumps({"horizon": 1}))
    with pytest.raises(UserError, match=r"grass/nmpc.json: sha256 \w+… does not match"):
        ControllerRecord.read(d)
