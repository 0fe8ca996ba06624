"""The robot bundle: formats against eager, manifest, verify, tampering, unsafe content, atomic."""

from __future__ import annotations

import json
import os
import shutil

import numpy as np
import pytest
import torch

from vinet_lightning.artifacts.bundle import MANIFEST, BundleError, load_bundle
from vinet_lightning.artifacts.manifest import SCHEMA, BundleManifest
from vinet_lightning.deploy.__main__ import main
from vinet_lightning.deploy.verify import verify_bundle


def _reseal(root, **changes) -> None:
    """Edit manifest fields and make the checksums anew (a second build would)."""
    from vinet_lightning.artifacts.bundle import hash_tree
    from vinet_lightning.artifacts.integrity import write_manifest, write_sums

    man = {**json.loads((root / MANIFEST).read_text()), **changes}
    man["files"] = hash_tree(root)
    write_manifest(root, man)
    write_sums(root)


def test_bundle_holds_every_format_and_setting(bundle):
    raw = json.loads((bundle / MANIFEST).read_text())
    assert raw["schema"] == SCHEMA == "vinet_bundle/2"
    # the description once: none of vinet_bundle/1's copies of its values
    assert not {"class_names", "catalog", "topics", "rates", "normalization", "inputs"} & set(raw)
    m = load_bundle(bundle).manifest
    assert BundleManifest.from_dict(raw, "manifest") == m and m.to_dict() == raw  # round trip
    assert m.class_names == ["black_carpet", "concrete", "grass", "soil", "mulch"]
    assert set(m.formats) == {"torchscript"}  # the default: the user's format only
    d = m.description
    # asphalt (unknown) is navigated by one of the model's controllers (the run's label table)
    assert d.catalog["name"] == "paper" and d.label_map["asphalt"] in m.class_names
    assert set(m.controllers) == set(m.class_names) and m.control_hz == 20.0
    assert d.imu_rate_hz == 30.0 and d.window == 60
    assert d.preprocessing["topics"]["imu"] == "/imu/data"
    assert m.scheduler["fallback"] == "black_carpet"
    assert {"python", "torch", "casadi", "numpy"} <= set(m.producer) and m.min_torch
    for fmt in m.formats:
        assert max(m.parity[fmt]["max_abs_diff"], m.parity[fmt]["batch1"]) <= 1e-5, fmt
    # the fewest samples that check batch 8 and batch 1, from the run's logs through the
    # preprocessing; uint8 patches as the robot gets them
    assert m.parity["inputs"].startswith("8 samples of 6 log(s) of ")
    with np.load(bundle / "perception/parity.npz") as z:
        assert z["image"].dtype == np.uint8 and len(z["image"]) == 8
        assert z["image"].reshape(8, -1).max(1).min() > 0  # real patches, not zeros
    for t, figs in m.controller_checks.items():
        assert "gp_export" not in figs and figs["gp_max_abs_diff"] <= 1e-6, t
        assert figs["nmpc_u_max_abs_diff"] <= 1e-6, t
        assert max(figs["compiled_u_max_abs_diff"], figs["compiled_plan_max_abs_diff"]) <= 1e-6
    c = m.nmpc_compiled
    assert c is not None and c.library == "nmpc/nmpc_compiled.so"
    assert len(c.source_sha256) == 64  # the C source itself is not shipped
    assert set(c.controllers) == set(m.controllers)
    m = raw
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

    from vinet_lightning.artifacts.controllers import ControllerRecord
    from vinet_lightning.control.nmpc_compiled import compile_solver, load_compiled
    from vinet_lightning.deploy.controllers import controller_checks

    m = load_bundle(bundle).manifest
    d = bundle / m.controllers[m.nmpc_compiled.controllers[0]]
    figs = controller_checks(d, d / "check.npz", load_compiled(bundle / "nmpc/nmpc_compiled.so"))
    assert max(figs["compiled_u_max_abs_diff"], figs["compiled_plan_max_abs_diff"]) <= 1e-6
    monkeypatch.setenv("VINET_NMPC_CACHE", str(tmp_path / "cache"))
    s = dataclasses.replace(ControllerRecord.read(d).nmpc, max_iter=1)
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
    assert "reads 'vinet_bundle/2', 'vinet_bundle/1'" in err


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


def test_build_from_the_registry_champion_imports_no_datamodule(trained, tmp_path, monkeypatch):
    """register -> promote -> deploy --model vinet@champion, in a fresh process: the parity
    samples come from the run's logs through the preprocessing, not from its datamodule
    (``vinet_lightning.data`` is never imported); a version without controllers is refused."""
    import subprocess
    import sys

    from vinet_lightning.registry.__main__ import main as registry

    root, ckpt, ctl = trained
    monkeypatch.setenv("MLFLOW_TRACKING_URI", f"sqlite:///{root / 'registry' / 'mlflow.db'}")
    monkeypatch.chdir(root)  # the run's config names its logs relative to here
    registry(["register", "--ckpt", str(ckpt), "--name", "bare"])
    registry(["register", "--ckpt", str(ckpt), "--controllers", str(ctl)])
    registry(["promote", "vinet", "latest", "--alias", "champion", "--force"])
    probe = (
        "import json, sys\n"
        "from vinet_lightning.deploy.__main__ import main\n"
        "try:\n"
        "    rc = main(sys.argv[1:])\n"
        "except SystemExit as e:\n"
        "    rc = e.code\n"
        "data = sorted(m for m in sys.modules if m.split('.')[:2] == ['vinet_lightning', 'data'])\n"
        "print(json.dumps({'rc': rc, 'data': data}))\n"
    )

    def deploy(*args: str) -> tuple[dict, str]:
        out = subprocess.run(
            [sys.executable, "-c", probe, *args, "--out", str(tmp_path / "dist")],
            capture_output=True,
            text=True,
            cwd=root,
            env={**os.environ, "OMP_NUM_THREADS": "1"},
            timeout=600,
        )
        return json.loads(out.stdout.strip().splitlines()[-1]), out.stderr

    got, err = deploy("--model", "bare/1")
    assert got["rc"] == 2 and "has no controllers" in err
    got, err = deploy("--model", "vinet@champion")
    assert got == {"rc": 0, "data": []}, err
    b = load_bundle(tmp_path / "dist" / "vinet-v1")
    m = b.manifest.model
    assert m.name == "vinet" and m.version == "1" and "champion" in m.aliases and m.run_id
    assert b.manifest.parity["inputs"].startswith("8 samples of 6 log(s) of ")
    assert verify_bundle(tmp_path / "dist" / "vinet-v1", say=lambda _: None)


def test_deploy_imports_no_module_by_name():
    """No ``importlib`` in deploy: every module it uses is an import anyone can see."""
    import ast
    from pathlib import Path

    import vinet_lightning.deploy as pkg

    for path in sorted(Path(pkg.__file__).parent.glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text("utf-8"))):
            names = (
                [a.name for a in node.names]
                if isinstance(node, ast.Import)
                else [node.module or ""]
                if isinstance(node, ast.ImportFrom)
                else []
            )
            assert not [n for n in names if n.split(".")[0] == "importlib"], path.name
