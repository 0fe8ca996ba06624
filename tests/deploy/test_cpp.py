"""C++: a small program compiled against the libtorch inside the torch wheel loads the bundle's
TorchScript model, runs uint8 + float inputs and prints the class scores Python computes."""

from __future__ import annotations

import os
import shutil
import subprocess
from importlib.resources import files

import numpy as np
import pytest
import torch


# slow (make test-slow): compiling against libtorch took 111 s + 65 s of fixture under load
@pytest.mark.slow
@pytest.mark.skipif(shutil.which("g++") is None, reason="no C++ compiler (apt-get install g++)")
def test_cpp_program_matches_python(bundle, tmp_path):
    src = files("vinet_lightning.deploy").joinpath("cpp/vinet_scores.cpp")
    t = os.path.dirname(torch.__file__)
    exe = tmp_path / "vinet_scores"
    cmd = [
        "g++",
        "-std=c++20",
        "-O1",
        str(src),
        f"-I{t}/include",
        f"-I{t}/include/torch/csrc/api/include",
        f"-L{t}/lib",
        "-ltorch",
        "-ltorch_cpu",
        "-lc10",
        f"-Wl,-rpath,{t}/lib",
        "-o",
        str(exe),
    ]
    subprocess.run(cmd, check=True, capture_output=True, timeout=600)
    with np.load(bundle / "perception/parity.npz") as z:
        image, imu, want = z["image"][:3], z["imu"][:3], z["probabilities"][:3]
    (tmp_path / "in.bin").write_bytes(image.tobytes() + imu.astype("<f4").tobytes())
    b, _, p, _ = image.shape
    out = subprocess.run(
        [
            str(exe),
            str(bundle / "perception/model.ts"),
            str(tmp_path / "in.bin"),
            str(b),
            str(p),
            str(imu.shape[1]),
            str(imu.shape[2]),
        ],
        check=True,
        capture_output=True,
        text=True,
        timeout=120,
    ).stdout
    got = np.array([[float(x) for x in line.split()] for line in out.strip().splitlines()])
    assert got.shape == want.shape and np.allclose(got, want, atol=1e-6)
