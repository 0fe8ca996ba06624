"""A checkpoint without a PerceptionSpec: the one clear error (what it lacks, how to get a usable
one) from `deploy build` and the registry's pyfunc model; with its preprocessing settings the spec
is derived on load and `lit.checkpoint upgrade` writes it in once."""

from __future__ import annotations

import pytest
import torch

from vinet_lightning.errors import UserError


def _old(ckpt, path, keep_prep: bool):
    raw = torch.load(ckpt, map_location="cpu", weights_only=True)
    raw["vinet"].pop("spec")
    if not keep_prep:
        for k in ("prep", "prep_fingerprint"):
            raw["VINetDataModule"].pop(k, None)
    torch.save(raw, path)
    return path


def test_a_checkpoint_without_a_spec_is_one_error_saying_how(trained, tmp_path, capsys):
    from vinet_lightning.deploy.__main__ import main
    from vinet_lightning.registry.pyfunc_model import VINetPyfunc

    _, ckpt, ctl = trained
    old = _old(ckpt, tmp_path / "old.ckpt", keep_prep=False)
    with pytest.raises(SystemExit) as info:
        main(["--ckpt", str(old), "--controllers", str(ctl), "--out", str(tmp_path / "dist")])
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: checkpoint {old}: no PerceptionSpec") and "Traceback" not in err
    assert "lit.checkpoint upgrade OLD NEW" in err and "retrain it" in err
    assert not (tmp_path / "dist" / "old").exists()
    with pytest.raises(UserError) as e:
        VINetPyfunc().load(str(old))
    assert str(e.value) == err.removeprefix("error: ").strip()  # the same words, one place


def test_a_checkpoint_with_its_preprocessing_gets_its_spec_and_upgrades_once(trained, tmp_path):
    from vinet_lightning.artifacts.checkpoint_dict import read_checkpoint_dict
    from vinet_lightning.lit.checkpoint import main as checkpoint_cli
    from vinet_lightning.registry.pyfunc_model import VINetPyfunc

    _, ckpt, _ = trained
    old = _old(ckpt, tmp_path / "old.ckpt", keep_prep=True)
    want = VINetPyfunc().load(str(ckpt)).spec
    assert VINetPyfunc().load(str(old)).spec == want  # derived from its sections on load
    assert checkpoint_cli(["upgrade", str(old), str(tmp_path / "new.ckpt")]) == 0
    assert read_checkpoint_dict(tmp_path / "new.ckpt")["vinet"]["spec"] == want.to_dict()
