"""The robot bundle: formats against eager, manifest, verify, tampering, unsafe content, atomic."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest
import torch

from vinet_lightning.deploy.__main__ import main
from vinet_lightning.deploy.bundle import MANIFEST, SCHEMA, BundleError, load_bundle
from vinet_lightning.deploy.verify import verify_bundle


def _reseal(root, **changes) -> None:
    """Edit manifest fields and make the checksums anew (a second build would)."""
    from vinet_lightning.deploy.bundle import hash_tree
    from vinet_lightning.deploy.integrity import write_manifest, write_sums

    man = {**json.loads((root / MANIFEST).read_text()), **changes}
    man["files"] = hash_tree(root)
    write_manifest(root, man)
    write_sums(root)


def test_bundle_holds_every_format_and_setting(bundle):
    m = json.loads((bundle / MANIFEST).read_text())
    assert m["schema"] == SCHEMA and m["class_names"] == [
        "black_carpet",
        "concrete",
        "grass",
        "soil",
        "mulch",
    ]
    assert set(m["formats"]) == {"torchscript"}  # the default: the user's format only
    # asphalt (unknown) is navigated by one of the model's controllers (the run's label table)
    assert m["catalog"]["name"] == "paper" and m["label_map"]["asphalt"] in m["class_names"]
    assert set(m["controllers"]) == set(m["class_names"])
    assert m["rates"]["imu_hz"] == 30.0 and m["preprocessing"]["window"] == 60
    assert m["topics"]["imu"] == "/imu/data" and m["scheduler"]["fallback"] == "black_carpet"
    assert {"python", "torch", "casadi", "numpy"} <= set(m["producer"]) and m["min_torch"]
    for fmt in m["formats"]:
        assert max(m["parity"][fmt]["max_abs_diff"], m["parity"][fmt]["batch1"]) <= 1e-5, fmt
    # the fewest samples that check batch 8 and batch 1; uint8 patches as the robot gets them
    assert m["parity"]["inputs"].startswith("8 validation samples")
    with np.load(bundle / "perception/parity.npz") as z:
        assert z["image"].dtype == np.uint8 and len(z["image"]) == 8
    for t, figs in m["controller_checks"].items():
        assert "gp_export" not in figs and figs["gp_max_abs_diff"] <= 1e-6, t
        assert figs["nmpc_u_max_abs_diff"] <= 1e-6, t
        assert max(figs["compiled_u_max_abs_diff"], figs["compiled_plan_max_abs_diff"]) <= 1e-6
    assert m["nmpc_compiled"]["library"] == "nmpc/nmpc_compiled.so"
    assert len(m["nmpc_compiled"]["source_sha256"]) == 64  # the C source itself is not shipped
    assert set(m["nmpc_compiled"]["controllers"]) == set(m["controllers"])
    assert (bundle.parent / "best.tar.gz").is_file()
    # every file but the manifest is listed with its sha256; no pickle file
    listed = set(m["files"])
    on_disk = {p.relative_to(bundle).as_posix() for p in bundle.rglob("*") if p.is_file()}
    assert on_disk - listed == {MANIFEST, "SHA256SUMS"}
    # each file once: what the runtime reads (and check.npz for verify), no gp.pt,
    # gp_casadi.casadi or nmpc_compiled.c
    for t in m["controllers"]:
        assert {p.name for p in (bundle / "controllers" / t).iterdir()} == {
            "gp.json",
            "gp.npz",
            "nmpc.json",
            "nmpc.casadi",
            "manifest.json",
            "check.npz",
        }, t
    assert sorted(p.name for p in (bundle / "nmpc").iterdir()) == ["nmpc_compiled.so"]
    assert not [p for p in on_disk if p.endswith((".pkl", ".pickle", ".ckpt"))]


def test_torchscript_takes_raw_inputs_batch_1_and_8(bundle, trained):
    from vinet_lightning.lit.checkpoint import load_vinet_checkpoint

    _, ckpt, _ = trained
    module, classes, mean, std, _channels, _ = load_vinet_checkpoint(ckpt)
    ts = torch.jit.load(str(bundle / "perception/model.ts")).eval()
    with np.load(bundle / "perception/parity.npz") as z:
        image, imu = torch.from_numpy(z["image"][:8]), torch.from_numpy(z["imu"][:8])
    assert image.dtype == torch.uint8 and imu.dtype == torch.float32
    with torch.no_grad():
        # eager on what training feeds: normalised IMU, the same patches
        norm = (imu - torch.tensor(mean, dtype=torch.float32)) / torch.tensor(
            std, dtype=torch.float32
        )
        want = torch.softmax(module.net(image, norm), 1)
        for b in (1, 8):
            got = ts(image[:b], imu[:b])
            assert got.shape == (b, len(classes))
            assert torch.allclose(got, want[:b], atol=1e-5)


def test_verify_passes_on_a_fresh_bundle_and_its_tarball(bundle, tmp_path, capsys):
    assert main(["verify", str(bundle)]) == 0
    assert "verified" in capsys.readouterr().out
    tar = tmp_path / "best.tar.gz"
    shutil.copy(bundle.parent / "best.tar.gz", tar)
    assert verify_bundle(tar, say=lambda _: None)["formats"]["torchscript"] <= 1e-5


def test_the_check_needs_the_compiled_nmpc_itself_to_answer(bundle, tmp_path, monkeypatch):
    """build's and verify's check of the compiled NMPC on a controller's stored problem: the
    bundle's library answers it (u and plan within 1e-6 of the stored portable answer); one
    stopped after one SQP iteration does not converge, and the portable solver's answer (the
    runtime's fallback) does not pass for it."""
    import dataclasses

    from vinet_lightning.config import from_dict
    from vinet_lightning.control.nmpc import NMPCSettings
    from vinet_lightning.control.nmpc_compiled import compile_solver, load_compiled
    from vinet_lightning.deploy.build import controller_checks

    m = json.loads((bundle / MANIFEST).read_text())
    d = bundle / m["controllers"][m["nmpc_compiled"]["controllers"][0]]
    figs = controller_checks(d, d / "check.npz", load_compiled(bundle / "nmpc/nmpc_compiled.so"))
    assert max(figs["compiled_u_max_abs_diff"], figs["compiled_plan_max_abs_diff"]) <= 1e-6
    monkeypatch.setenv("VINET_NMPC_CACHE", str(tmp_path / "cache"))
    s = from_dict(NMPCSettings, json.loads((d / "nmpc.json").read_text()), "nmpc.json")
    s = dataclasses.replace(s, max_iter=1)
    one = load_compiled(compile_solver(s, tmp_path).library)
    with pytest.raises(BundleError, match="did not converge on the stored problem"):
        controller_checks(d, d / "check.npz", one)


def test_a_one_byte_change_to_any_file_is_named(bundle, tmp_path):
    copy = tmp_path / "b"
    shutil.copytree(bundle, copy)
    files = sorted(p for p in copy.rglob("*") if p.is_file())
    assert len(files) > 20
    for p in files:
        data = p.read_bytes()
        p.write_bytes(data[:-1] + bytes([data[-1] ^ 0x01]))
        rel = p.relative_to(copy).as_posix()
        with pytest.raises(BundleError) as info:
            load_bundle(copy)
        assert rel in str(info.value), rel
        p.write_bytes(data)
    load_bundle(copy)  # restored: fine again


def test_missing_file_unknown_schema_and_pickles_are_refused(bundle, tmp_path, capsys):
    copy = tmp_path / "b"
    shutil.copytree(bundle, copy)
    (copy / "controllers/soil/nmpc.casadi").rename(tmp_path / "nmpc.casadi")
    with pytest.raises(BundleError, match=r"controllers/soil/nmpc.casadi is missing"):
        load_bundle(copy)
    (tmp_path / "nmpc.casadi").rename(copy / "controllers/soil/nmpc.casadi")
    # a pickle placed in the bundle (not listed), even disguised by its extension
    import pickle

    (copy / "perception/extra.bin").write_bytes(pickle.dumps({"x": 1}))
    with pytest.raises(BundleError, match=r"perception/extra.bin: a pickle stream"):
        load_bundle(copy)
    (copy / "perception/extra.bin").unlink()
    torch.save({"w": torch.zeros(2)}, copy / "weights.zip")
    with pytest.raises(BundleError, match=r"weights.zip: a zip with pickled data"):
        load_bundle(copy)
    (copy / "weights.zip").unlink()
    _reseal(copy, schema="vinet_bundle/99")  # checksums made anew: the schema is what fails
    with pytest.raises(SystemExit) as info:
        main(["verify", str(copy)])
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert "unknown schema 'vinet_bundle/99'" in err and "Traceback" not in err


def test_a_newer_torch_requirement_is_said_plainly(bundle, tmp_path):
    copy = tmp_path / "b"
    shutil.copytree(bundle, copy)
    _reseal(copy, min_torch="99.0")
    with pytest.raises(BundleError, match=r"needs torch >= 99.0 .* this machine has 2\."):
        verify_bundle(copy, say=lambda _: None)


def test_no_controllers_or_a_missing_class_stops_the_build_leaving_nothing(
    trained, tmp_path, capsys
):
    root, ckpt, ctl = trained
    out = tmp_path / "dist"
    # a model version without controllers
    with pytest.raises(SystemExit):
        main(
            [
                "--ckpt",
                str(ckpt),
                "--out",
                str(out),
                "--data",
                str(root / "logs"),
                "--formats",
                "torchscript",
            ]
        )
    assert "has no controllers; its classes need black_carpet" in capsys.readouterr().err
    # controllers lacking a class the model predicts
    partial = tmp_path / "partial"
    shutil.copytree(ctl, partial)
    shutil.rmtree(partial / "mulch")
    with pytest.raises(SystemExit):
        main(
            [
                "--ckpt",
                str(ckpt),
                "--controllers",
                str(partial),
                "--out",
                str(out),
                "--data",
                str(root / "logs"),
                "--formats",
                "torchscript",
            ]
        )
    assert "no controller for mulch" in capsys.readouterr().err
    leftovers = list(out.iterdir()) if out.exists() else []
    assert leftovers == [], leftovers  # no finished-looking bundle, no temporary folder


def test_build_from_the_registry_champion(trained, tmp_path, monkeypatch, capsys):
    """register -> promote -> deploy --model vinet@champion; a version without controllers is
    refused by the build."""
    from vinet_lightning.registry.__main__ import main as registry

    root, ckpt, ctl = trained
    monkeypatch.setenv("MLFLOW_TRACKING_URI", f"sqlite:///{root / 'registry' / 'mlflow.db'}")
    monkeypatch.chdir(root)  # the run's config names its logs relative to here
    registry(["register", "--ckpt", str(ckpt), "--name", "bare"])
    with pytest.raises(SystemExit):
        main(["--model", "bare/1", "--out", str(tmp_path / "dist"), "--formats", "torchscript"])
    assert "has no controllers" in capsys.readouterr().err
    registry(["register", "--ckpt", str(ckpt), "--controllers", str(ctl)])
    registry(["promote", "vinet", "latest", "--alias", "champion", "--force"])
    assert (
        main(
            [
                "--model",
                "vinet@champion",
                "--out",
                str(tmp_path / "dist"),
                "--formats",
                "torchscript",
            ]
        )
        == 0
    )
    m = json.loads((tmp_path / "dist" / "vinet-v1" / MANIFEST).read_text())
    assert m["model"]["name"] == "vinet" and m["model"]["version"] == "1"
    assert "champion" in m["model"]["aliases"] and m["model"]["run_id"]
    assert verify_bundle(tmp_path / "dist" / "vinet-v1", say=lambda _: None)
