"""TensorRT: an FP16 engine from the ONNX where CUDA and TensorRT are present; elsewhere
``--formats ... tensorrt`` is one clear error before any work (README: trtexec on the Orin)."""

from __future__ import annotations

import importlib.util

import numpy as np
import pytest
import torch

from vinet_lightning.deploy import export as ex
from vinet_lightning.deploy.options import BuildOptions
from vinet_lightning.deploy.perception_export import check_tensorrt, export_tensorrt
from vinet_lightning.errors import UserError

needs_trt = pytest.mark.skipif(
    not torch.cuda.is_available() or importlib.util.find_spec("tensorrt") is None,
    reason="needs a CUDA device and the tensorrt package",
)


class _Tiny(torch.nn.Module):
    """(uint8 image, float imu) -> probabilities, like the raw-input model."""

    def __init__(self) -> None:
        super().__init__()
        self.conv = torch.nn.Conv2d(3, 4, 3, stride=4)
        self.fc = torch.nn.Linear(4 + 8, 3)

    def forward(self, image: torch.Tensor, imu: torch.Tensor) -> torch.Tensor:
        x = self.conv(image.float() / 255.0).mean((2, 3))
        return torch.softmax(self.fc(torch.cat([x, imu.mean(1)], 1)), 1)


@pytest.mark.skipif(torch.cuda.is_available(), reason="the no-CUDA path")
def test_without_cuda_tensorrt_is_one_error_before_any_work(trained, tmp_path, capsys):
    from vinet_lightning.deploy.__main__ import main

    with pytest.raises(UserError, match=r"--formats tensorrt: no CUDA device here") as info:
        check_tensorrt(BuildOptions(formats=("torchscript", "onnx", "tensorrt")))
    assert "trtexec --onnx=perception/model.onnx --fp16" in str(info.value)  # how to get one
    check_tensorrt(BuildOptions(formats=("torchscript", "onnx")))  # not asked: nothing to say
    assert ex.run_tensorrt(tmp_path / "model.engine", np.zeros(1), np.zeros(1)) is None
    _, ckpt, ctl = trained
    out = tmp_path / "dist"
    with pytest.raises(SystemExit) as exit_:
        main(
            [
                "--ckpt",
                str(ckpt),
                "--controllers",
                str(ctl),
                "--out",
                str(out),
                "--formats",
                "torchscript",
                "onnx",
                "tensorrt",
            ]
        )
    assert exit_.value.code == 2
    err = capsys.readouterr().err
    assert (
        err.startswith("error: --formats tensorrt: no CUDA device here") and "Traceback" not in err
    )
    assert not out.exists() or not list(out.iterdir())  # nothing built


@needs_trt
def test_fp16_engine_matches_eager(tmp_path):
    if not ex.onnx_available():
        pytest.skip("onnx/onnxscript not installed")
    torch.manual_seed(0)
    model = _Tiny().eval()
    image = torch.randint(0, 256, (8, 3, 32, 32), dtype=torch.uint8)
    imu = torch.randn(8, 10, 8)
    with torch.no_grad():
        ref = model(image, imu).numpy()
    ex.export_onnx(model, image, imu, tmp_path / "model.onnx")
    np.savez(tmp_path / "parity.npz", image=image.numpy(), imu=imu.numpy(), probabilities=ref)
    exported = {"formats": {"onnx": "perception/model.onnx"}, "parity": {}}
    export_tensorrt(tmp_path, exported, BuildOptions(formats=("onnx", "tensorrt")), print)
    assert exported["formats"]["tensorrt"] == "perception/model.engine"
    par = exported["parity"]["tensorrt"]
    assert par["dtype"] == "float16" and max(par["max_abs_diff"], par["batch1"]) <= 1e-2
    got = ex.run_tensorrt(tmp_path / "model.engine", image.numpy()[:1], imu.numpy()[:1])
    assert ex.max_abs_diff(got, ref[:1]) <= ex.TRT_FP16_TOL
