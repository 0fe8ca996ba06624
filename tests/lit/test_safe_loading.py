"""Issue 19.2: a crafted checkpoint (a pickle payload that would write a marker file) is one clear
error in every CLI and in the pyfunc model, and nothing of it runs."""

from __future__ import annotations

import builtins
import subprocess
import sys
from pathlib import Path

import pytest
import torch

from conftest import QUICK, SYNTHETIC
from vinet_lightning.errors import UserError

SYNTHETIC_QUICK = ["--config", SYNTHETIC, *QUICK]


class _Payload:
    """Unpickling this runs ``exec`` of a line that creates the marker file."""

    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def __reduce__(self):
        return (builtins.exec, (f"open({str(self.marker)!r}, 'w').write('ran')",))


def craft(path: Path, marker: Path) -> Path:
    """A file laid out like a VINet checkpoint with the payload among its sections."""
    torch.save(
        {
            "state_dict": {},
            "vinet": {"net": {}, "class_names": ["a", "b"]},
            "hyper_parameters": {"payload": _Payload(marker)},
        },
        path,
    )
    return path


@pytest.fixture
def evil(tmp_path):
    marker = tmp_path / "marker"
    return craft(tmp_path / "evil.ckpt", marker), marker


def test_the_payload_is_real(evil):
    """The crafted file does run code under a full unpickle (so the refusals below mean it)."""
    path, marker = evil
    code = f"import torch; torch.load({str(path)!r}, weights_only=False)"
    subprocess.run([sys.executable, "-c", code], check=False, capture_output=True, timeout=120)
    assert marker.read_text() == "ran"


def test_readers_refuse_it(evil):
    from vinet_lightning.artifacts.checkpoint_dict import CheckpointRefused, read_checkpoint_dict
    from vinet_lightning.lit.checkpoint import load_vinet_checkpoint
    from vinet_lightning.registry.model_record import read_model_checkpoint
    from vinet_lightning.registry.pyfunc_model import VINetPyfunc

    path, marker = evil
    for call in (
        lambda: read_checkpoint_dict(path),
        lambda: load_vinet_checkpoint(path),
        lambda: read_model_checkpoint(path),
        lambda: VINetPyfunc().load(str(path)),
    ):
        with pytest.raises(
            CheckpointRefused,
            match=r"refused: it holds the pickled global "
            r"`(builtins\.)?exec`.*nothing in it was run",
        ) as info:
            call()
        assert str(path) in str(info.value)
        assert "\n" not in str(info.value)
    assert not marker.exists()


def _cli_refuses(main, argv, marker, capsys, option):
    with pytest.raises(SystemExit) as info:
        main(argv)
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert f"error: {option}" in err and "refused" in err and "nothing in it was run" in err
    assert "Traceback" not in err
    assert not marker.exists()


@pytest.mark.parametrize("stage", ["fit", "test"])
def test_training_cli_refuses_it(workdir, evil, capsys, stage):
    from vinet_lightning.__main__ import main

    path, marker = evil
    _cli_refuses(
        main, [stage, *SYNTHETIC_QUICK, "--ckpt_path", str(path)], marker, capsys, "--ckpt_path"
    )
    assert not (workdir / "runs").exists()  # nothing was built or trained


def test_registry_and_deploy_refuse_it(workdir, evil, capsys):
    from vinet_lightning.deploy.__main__ import main as deploy
    from vinet_lightning.registry.__main__ import main as registry

    path, marker = evil
    uri = f"sqlite:///{workdir / 'registry.db'}"
    _cli_refuses(
        registry,
        ["--tracking-uri", uri, "register", "--ckpt", str(path), "--controllers", str(workdir)],
        marker,
        capsys,
        "checkpoint",
    )
    _cli_refuses(
        deploy,
        [
            "build",
            "--ckpt",
            str(path),
            "--controllers",
            str(workdir),
            "--out",
            str(workdir / "dist"),
        ],
        marker,
        capsys,
        "checkpoint",
    )
    assert not (workdir / "dist").exists()


def test_a_real_checkpoint_still_loads(tmp_path):
    """Weights only reads what fit writes (tensors, plain data): nothing to allow-list."""
    from vinet_lightning.artifacts.checkpoint_dict import read_checkpoint_dict

    path = tmp_path / "plain.ckpt"
    torch.save({"state_dict": {"w": torch.ones(2)}, "vinet": {"net": {"window": 60}}}, path)
    assert read_checkpoint_dict(path)["vinet"]["net"]["window"] == 60
    junk = tmp_path / "junk.ckpt"
    junk.write_bytes(b"not a checkpoint")
    with pytest.raises(UserError, match="not a readable PyTorch checkpoint"):
        read_checkpoint_dict(junk)
