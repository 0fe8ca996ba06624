"""Tampered bundles: each refused by `deploy verify` and the runtime with one error naming it;
nothing executed, nothing written. One bundle per session (tests/bundle_fixtures.py), one copy
per tamper."""

from __future__ import annotations

import io
import json
import pickle
import shutil
import tarfile
import tempfile
import zipfile
from pathlib import Path

import pytest

from vinet_lightning.artifacts.bundle import MANIFEST, SIGNATURE, SUMS, BundleError, hash_tree
from vinet_lightning.artifacts.integrity import write_manifest, write_sums
from vinet_lightning.deploy.__main__ import main
from vinet_lightning.runtime.robot_bundle import open_bundle


class _Payload:
    """Unpickling it would create the file ``marker``: proof that nothing ran."""

    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def __reduce__(self):
        return (open, (str(self.marker), "w"))


def _copy(bundle: Path, tmp_path: Path) -> Path:
    return Path(shutil.copytree(bundle, tmp_path / "b"))


def _reseal(root: Path, **changes) -> None:
    """What an attacker with write access (or a second build) does: new hashes everywhere."""
    man = json.loads((root / MANIFEST).read_text())
    man.update(changes)
    man["files"] = hash_tree(root)
    write_manifest(root, man)
    write_sums(root)


def _tree(root: Path) -> dict[str, bytes]:
    return {p.relative_to(root).as_posix(): p.read_bytes() for p in root.rglob("*") if p.is_file()}


def _temp_bundles() -> set[str]:
    return {p.name for p in Path(tempfile.gettempdir()).glob("vinet-bundle-*")}


def _refused(root: Path, capsys, *args: str, runtime: bool = True) -> str:
    """`deploy verify` exits 2 with one `error:` line and no traceback; the runtime refuses too
    (``runtime``); the bundle is byte-for-byte unchanged and no temporary folder is left. The
    message."""
    before, temps = _tree(root) if root.is_dir() else None, _temp_bundles()
    with pytest.raises(SystemExit) as info:
        main(["verify", str(root), *args])
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and "Traceback" not in err, err
    key = [a for a in args if a.endswith(".pub")]
    if runtime:
        with pytest.raises(BundleError):
            open_bundle(root, require_signature=key[0] if key else None)
    if before is not None:
        assert _tree(root) == before
    assert _temp_bundles() == temps
    return err


def test_a_manifest_field_edit_is_named(bundle, tmp_path, capsys):
    root = _copy(bundle, tmp_path)
    man = json.loads((root / MANIFEST).read_text())
    man["navigation"]["grass"] = "mulch"
    man["scheduler"]["timeout_s"] = 100.0
    write_manifest(root, man)  # even written in the canonical form
    assert "manifest.json: sha256 differs from SHA256SUMS" in _refused(root, capsys)
    # the same document spelled differently: still an edit
    (root / MANIFEST).write_text(json.dumps(json.loads((bundle / MANIFEST).read_text())))
    assert "manifest.json" in _refused(root, capsys)


def test_any_byte_of_any_file_is_named(bundle, tmp_path):
    root = _copy(bundle, tmp_path)
    files = sorted(p for p in root.rglob("*") if p.is_file())
    assert {SUMS, MANIFEST, "nmpc/nmpc_compiled.so"} <= {
        p.relative_to(root).as_posix() for p in files
    }
    for p in files:
        data = p.read_bytes()
        p.write_bytes(data[:-1] + bytes([data[-1] ^ 0x01]))
        rel = p.relative_to(root).as_posix()
        with pytest.raises(BundleError) as info:
            open_bundle(root)
        assert (rel if rel != SUMS else SUMS) in str(info.value), rel
        p.write_bytes(data)
    open_bundle(root)  # restored: fine again


def test_a_removed_an_added_or_a_linked_file_is_named(bundle, tmp_path, capsys):
    root = _copy(bundle, tmp_path)
    gp = root / "controllers/soil/gp.npz"
    gp.rename(tmp_path / "gp.npz")
    assert "controllers/soil/gp.npz is missing (listed in SHA256SUMS)" in _refused(root, capsys)
    (tmp_path / "gp.npz").rename(gp)
    (root / "perception/notes.txt").write_text("hello")
    assert "perception/notes.txt is not listed in SHA256SUMS" in _refused(root, capsys)
    (root / "perception/notes.txt").unlink()
    (root / "perception/link.ts").symlink_to(root / "perception/model.ts")
    assert "perception/link.ts is a link" in _refused(root, capsys)
    (root / "perception/link.ts").unlink()
    (root / SUMS).unlink()
    assert "no SHA256SUMS" in _refused(root, capsys)


def test_signatures(bundle, tmp_path, capsys):
    keys = tmp_path / "keys"
    assert main(["keygen", str(keys / "a.key")]) == 0
    assert main(["keygen", str(keys / "b.key")]) == 0
    assert (keys / "a.key").stat().st_mode & 0o077 == 0  # private key: owner only
    with pytest.raises(SystemExit):
        main(["keygen", str(keys / "a.key")])  # never overwritten silently
    capsys.readouterr()
    root = _copy(bundle, tmp_path)
    # unsigned bundle, signature required
    assert "no SHA256SUMS.sig" in _refused(root, capsys, "--key", str(keys / "a.key.pub"))
    from vinet_lightning.artifacts.signing import sign_bundle

    sign_bundle(root, keys / "a.key")
    assert main(["verify", str(root), "--key", str(keys / "a.key.pub")]) == 0
    assert "signed by" in capsys.readouterr().out
    rb = open_bundle(root, require_signature=keys / "a.key.pub")
    assert rb.bundle.signed_by
    # another key does not vouch for it
    err = _refused(root, capsys, "--key", str(keys / "b.key.pub"))
    assert "SHA256SUMS.sig: the signature made with another key" in err
    # a resealed edit (new hashes everywhere) passes the checksums but not the signature
    _reseal(
        root,
        navigation={**json.loads((root / MANIFEST).read_text())["navigation"], "grass": "mulch"},
    )
    err = _refused(root, capsys, "--key", str(keys / "a.key.pub"))
    assert "does not match the bundle's checksums" in err
    # a damaged signature file
    (root / SIGNATURE).write_text("{not json")
    assert "SHA256SUMS.sig: not a signature file" in _refused(
        root, capsys, "--key", str(keys / "a.key.pub")
    )
    # a private key where the public one belongs: one clear error
    with pytest.raises(SystemExit):
        main(["verify", str(root), "--key", str(keys / "a.key")])
    assert "not an unencrypted public key in PEM" in capsys.readouterr().err


def _with_entry(ts: Path, entry: str, data: bytes, replace: bool) -> None:
    src = zipfile.ZipFile(io.BytesIO(ts.read_bytes()))
    with zipfile.ZipFile(ts, "w") as out:
        names = src.namelist()
        for n in names:
            if not (replace and n.endswith(entry)):
                out.writestr(n, src.read(n))
        top = names[0].split("/")[0]
        out.writestr(f"{top}/{entry}", data)


@pytest.mark.parametrize(
    ("entry", "replace", "protocol"),
    [("constants.pkl", True, 2), ("data/99", False, 0), ("code/__torch__.py.debug_pkl", False, 1)],
)
def test_a_pickle_with_a_foreign_global_is_refused_unrun(
    bundle, tmp_path, capsys, entry, replace, protocol
):
    root = _copy(bundle, tmp_path)
    marker = tmp_path / "pwned"
    payload = pickle.dumps(_Payload(marker), protocol=protocol)
    ts = root / "perception/model.ts"  # the bundle's TorchScript zip
    _with_entry(ts, entry, payload, replace)
    _reseal(root)  # reseal everything, so that only the pickle check stands in the way
    err = _refused(root, capsys)
    assert "perception/model.ts: entry" in err and entry in err
    assert "pickles the global io.open" in err  # pickle spells builtins.open as io.open
    assert not marker.exists()


def test_a_bare_pickle_of_any_protocol_is_refused(bundle, tmp_path, capsys):
    root = _copy(bundle, tmp_path)
    for proto in (0, 1, 5):
        (root / "perception/extra.bin").write_bytes(pickle.dumps({"w": [1.0]}, protocol=proto))
        _reseal(root)
        assert "perception/extra.bin: a pickle stream" in _refused(root, capsys), proto


def test_a_format_that_cannot_be_checked_fails_unless_allowed(bundle, tmp_path, capsys):
    import torch

    if torch.cuda.is_available():
        pytest.skip("TensorRT could run here; the unchecked case needs a machine without CUDA")
    root = _copy(bundle, tmp_path)
    (root / "perception/model.engine").write_bytes(b"an engine built on another machine")
    man = json.loads((root / MANIFEST).read_text())
    _reseal(root, formats={**man["formats"], "tensorrt": "perception/model.engine"})
    err = _refused(root, capsys, runtime=False)  # the runtime runs TorchScript only
    assert "perception/model.engine: format tensorrt cannot be checked here" in err
    assert "--allow-unchecked tensorrt" in err
    assert main(["verify", str(root), "--allow-unchecked", "tensorrt"]) == 0
    assert "tensorrt     NOT checked" in capsys.readouterr().out


def test_a_tarball_is_checked_itself_never_a_folder_beside_it(bundle, tmp_path, capsys):
    dist = tmp_path / "dist"
    dist.mkdir()
    tar = dist / "best.tar.gz"
    shutil.copy(bundle.parent / "best.tar.gz", tar)
    stale = Path(shutil.copytree(bundle, dist / "best"))
    (stale / "perception/model.ts").write_bytes(b"stale")  # a damaged folder beside it
    temps = _temp_bundles()
    assert main(["verify", str(tar)]) == 0  # the archive's own contents
    assert _temp_bundles() == temps  # its temporary folder is gone
    capsys.readouterr()
    # and a tampered archive fails even with a good folder beside it
    shutil.rmtree(stale)
    shutil.copytree(bundle, stale)
    evil = dist / "evil.tar.gz"
    with tarfile.open(evil, "w:gz") as tf:
        for p in sorted(bundle.rglob("*")):
            rel = p.relative_to(bundle).as_posix()
            info = tf.gettarinfo(str(p), arcname=f"evil/{rel}")
            if rel == MANIFEST:
                data = p.read_bytes().replace(b'"grass": "grass"', b'"grass": "mulch"')
                info.size = len(data)
                tf.addfile(info, io.BytesIO(data))
            elif p.is_file():
                with p.open("rb") as fh:
                    tf.addfile(info, fh)
            else:
                tf.addfile(info)
    shutil.copytree(bundle, dist / "evil")
    assert "manifest.json: sha256 differs" in _refused(evil, capsys)
    # a member outside the bundle folder
    bad = dist / "bad.tar.gz"
    with tarfile.open(bad, "w:gz") as tf:
        info = tarfile.TarInfo("../escape.txt")
        info.size = 1
        tf.addfile(info, io.BytesIO(b"x"))
    assert "member '../escape.txt'" in _refused(bad, capsys)
    assert not (tmp_path / "escape.txt").exists()
