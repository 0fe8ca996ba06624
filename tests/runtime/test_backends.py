"""One inference path: every perception backend available here gives the eager model's
probabilities on the same raw inputs (real uint8 patches and raw IMU windows; atol 1e-5, fp32,
batch 8 and batch 1), and a backend whose format the bundle lacks is one clear error."""

from __future__ import annotations

import shutil

import numpy as np
import pytest

from vinet_lightning.errors import UserError

TOL = 1e-5


@pytest.fixture(scope="module")
def exported(trained, bundle, tmp_path_factory):
    """(spec, eager Perception, {format: file}, raw inputs) of the session checkpoint, exported
    to every format this machine can write."""
    import torch

    from vinet_lightning.deploy import export as ex
    from vinet_lightning.lit.checkpoint import load_vinet_checkpoint
    from vinet_lightning.models.raw_input import RawInputVINet
    from vinet_lightning.perception import Perception

    _, ckpt, _ = trained
    module = load_vinet_checkpoint(ckpt)[0]
    spec = module.spec
    model = RawInputVINet(module.net, spec.imu_mean, spec.imu_std).eval()
    with np.load(bundle / "perception/parity.npz") as z:  # the build's real validation inputs
        image, imu = z["image"], z["imu"]
    out = tmp_path_factory.mktemp("backends")
    ti, tu = torch.from_numpy(image), torch.from_numpy(imu)
    files = {
        "torchscript": ex.export_torchscript(model, out / "model.ts"),
        "pt2": ex.export_pt2(model, ti, tu, out / "model.pt2"),
    }
    if ex.onnx_available():
        files["onnx"] = ex.export_onnx(model, ti, tu, out / "model.onnx")
    return spec, Perception.eager(spec, model), files, image, imu


@pytest.mark.parametrize("backend", ["torchscript", "onnxruntime", "pt2"])
def test_every_backend_matches_eager_on_the_same_raw_inputs(exported, backend):
    from vinet_lightning.perception import Perception
    from vinet_lightning.perception.backends import FORMAT_OF

    spec, eager, files, image, imu = exported
    if FORMAT_OF[backend] not in files:
        pytest.skip("onnx/onnxscript not installed: no ONNX export here")
    if backend == "onnxruntime":
        pytest.importorskip("onnxruntime")
    per = Perception.from_files(spec, files, backend, threads=1)
    assert image.dtype == np.uint8 and len(image) == 8
    for b in (8, 1):
        want = eager.predict(image[:b], imu[:b])
        got = per.predict(image[:b], imu[:b])
        assert got.shape == want.shape == (b, len(spec.class_names))
        assert np.abs(got - want).max() <= TOL, (backend, b)
    one = per(0.0, image[0], imu[0])  # the robot's call
    assert one.terrain == spec.class_names[int(np.argmax(eager.predict(image[:1], imu[:1])))]


def test_a_backend_the_bundle_lacks_says_how_to_build_it(robot_bundle):
    from vinet_lightning.runtime.perception import bundle_perception

    assert set(robot_bundle.manifest.formats) == {"torchscript"}  # the default build
    for backend, fmt in (("onnxruntime", "onnx"), ("pt2", "pt2")):
        with pytest.raises(UserError) as info:
            bundle_perception(robot_bundle, backend)
        msg = str(info.value)
        assert f"--backend {backend}: the bundle has no '{fmt}' model" in msg
        assert f"deploy build --formats torchscript {fmt}" in msg
    with pytest.raises(UserError, match=r"--backend 'tflite' is not one of torchscript"):
        bundle_perception(robot_bundle, "tflite")


@pytest.mark.slow
@pytest.mark.skipif(shutil.which("g++") is None, reason="AOTInductor needs a C++ compiler")
def test_pt2_prefers_a_loadable_aoti_package_and_falls_back_from_a_foreign_one(exported, tmp_path):
    from vinet_lightning.deploy import export as ex
    from vinet_lightning.perception import Perception

    spec, eager, files, image, imu = exported
    pkg = ex.export_aoti(files["pt2"], tmp_path / "model.aoti.pt2")
    per = Perception.from_files(spec, {**files, "pt2_aoti": pkg}, "pt2", threads=1)
    for b in (8, 1):
        assert (
            np.abs(per.predict(image[:b], imu[:b]) - eager.predict(image[:b], imu[:b])).max() <= TOL
        )
    foreign = tmp_path / "foreign.aoti.pt2"  # what another machine's package is here: unloadable
    foreign.write_bytes(b"PK\x05\x06" + bytes(18))
    with pytest.warns(UserWarning, match=r"does not load here .* running the exported program"):
        per = Perception.from_files(spec, {**files, "pt2_aoti": foreign}, "pt2", threads=1)
    assert np.abs(per.predict(image, imu) - eager.predict(image, imu)).max() <= TOL
    assert ex.run_aoti(foreign, image, imu) is None  # verify: "cannot be checked here"
