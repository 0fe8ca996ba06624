"""Ed25519 signatures of a bundle's ``SHA256SUMS`` (and so of every byte of the bundle).

``deploy keygen`` writes a private key (PEM, mode 0600) and its public key; ``deploy build
--sign KEY`` writes ``SHA256SUMS.sig``; ``deploy verify --key PUB`` and ``runtime
--require-signature PUB`` refuse a bundle whose signature is missing, damaged or made with
another key. Needs the ``cryptography`` package (a dependency of vinet_lightning).
"""

from __future__ import annotations

import base64
import hashlib
import json
import os
from pathlib import Path

from vinet_lightning.artifacts.integrity import SIGNATURE, SUMS, IntegrityError
from vinet_lightning.errors import UserError

__all__ = ["check_private_key", "generate_keypair", "key_id", "sign_bundle", "verify_signature"]

_ALG = "ed25519"


def _raw_public(pub) -> bytes:
    from cryptography.hazmat.primitives import serialization

    return pub.public_bytes(serialization.Encoding.Raw, serialization.PublicFormat.Raw)


def key_id(pub) -> str:
    """First 16 hex digits of the sha256 of the raw public key (names the key in messages)."""
    return hashlib.sha256(_raw_public(pub)).hexdigest()[:16]


def generate_keypair(private: str | os.PathLike[str], force: bool = False) -> tuple[Path, Path]:
    """Write ``private`` (PEM, 0600) and ``private.pub`` (PEM); refuses to overwrite."""
    from cryptography.hazmat.primitives import serialization
    from cryptography.hazmat.primitives.asymmetric.ed25519 import Ed25519PrivateKey

    from vinet_lightning.atomic import atomic_path, check_overwrite

    priv_path = Path(private)
    pub_path = priv_path.with_name(priv_path.name + ".pub")
    check_overwrite(priv_path, force)
    check_overwrite(pub_path, force)
    key = Ed25519PrivateKey.generate()
    pem = key.private_bytes(
        serialization.Encoding.PEM, serialization.PrivateFormat.PKCS8, serialization.NoEncryption()
    )
    pub = key.public_key().public_bytes(
        serialization.Encoding.PEM, serialization.PublicFormat.SubjectPublicKeyInfo
    )
    with atomic_path(priv_path) as tmp:
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
        with os.fdopen(fd, "wb") as fh:
            fh.write(pem)
    with atomic_path(pub_path) as tmp:
        tmp.write_bytes(pub)
    return priv_path, pub_path


def _load(path: str | os.PathLike[str], private: bool):
    from cryptography.hazmat.primitives import serialization
    from cryptography.hazmat.primitives.asymmetric import ed25519

    p = Path(path)
    what = "private" if private else "public"
    if not p.is_file():
        raise UserError(
            f"{p}: no such {what} key file (make a pair with `python -m "
            "vinet_lightning.deploy keygen KEY`)"
        )
    data = p.read_bytes()
    try:
        key = (
            serialization.load_pem_private_key(data, password=None)
            if private
            else serialization.load_pem_public_key(data)
        )
    except (ValueError, TypeError) as exc:
        raise UserError(
            f"{p}: not an unencrypted {what} key in PEM ({exc}); use the files "
            "`deploy keygen` writes"
        ) from None
    want = ed25519.Ed25519PrivateKey if private else ed25519.Ed25519PublicKey
    if not isinstance(key, want):
        raise UserError(f"{p}: a {type(key).__name__}, not an Ed25519 {what} key")
    return key


def check_private_key(private_key: str | os.PathLike[str]) -> str:
    """The key id of a usable private key file (a build checks it before any slow work)."""
    return key_id(_load(private_key, private=True).public_key())


def sign_bundle(root: Path, private_key: str | os.PathLike[str]) -> str:
    """Write ``root/SHA256SUMS.sig`` for ``root/SHA256SUMS``; returns the key id."""
    key = _load(private_key, private=True)
    data = (root / SUMS).read_bytes()
    sig = key.sign(data)
    key.public_key().verify(sig, data)  # raises if the key pair is broken
    kid = key_id(key.public_key())
    doc = {
        "algorithm": _ALG,
        "key_id": kid,
        "signs": SUMS,
        "signature": base64.b64encode(sig).decode("ascii"),
    }
    (root / SIGNATURE).write_text(json.dumps(doc, indent=2, sort_keys=True) + "\n", "utf-8")
    return kid


def verify_signature(root: Path, public_key: str | os.PathLike[str]) -> str:
    """Check ``root/SHA256SUMS.sig`` against ``public_key``; the key id, else IntegrityError."""
    from cryptography.exceptions import InvalidSignature

    pub = _load(public_key, private=False)
    kid = key_id(pub)
    path = root / SIGNATURE
    if not path.is_file():
        raise IntegrityError(
            f"{root}: no {SIGNATURE}, and a signature by key {kid} "
            f"({public_key}) is required; build it with `--sign KEY`"
        )
    try:
        doc = json.loads(path.read_text("utf-8"))
        sig = base64.b64decode(doc["signature"], validate=True)
        alg = doc["algorithm"]
    except (ValueError, KeyError, TypeError, UnicodeDecodeError):
        raise IntegrityError(f"{path}: not a signature file (damaged)") from None
    if alg != _ALG:
        raise IntegrityError(f"{path}: algorithm {alg!r}, expected {_ALG!r}")
    try:
        pub.verify(sig, (root / SUMS).read_bytes())
    except InvalidSignature:
        other = doc.get("key_id")
        why = (
            f"made with another key ({other})"
            if other != kid
            else "does not match the bundle's checksums"
        )
        raise IntegrityError(
            f"{path}: the signature {why}; key {kid} ({public_key}) does not vouch for this bundle"
        ) from None
    return kid
