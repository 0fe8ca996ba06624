"""Refuse pickles in a bundle: walk every pickle stream with ``pickletools``, by content, not name.

A bundle holds no bare pickle. The only pickles allowed are those inside a TorchScript archive,
and there only the globals TorchScript's own pickler writes (its class types under
``__torch__``, tensor rebuilds, storages, ``OrderedDict`` and the ``torch.jit._pickle`` list
builders): torch's C++ unpickler resolves exactly those, never an importable Python callable.
Every entry of every zip is parsed, whatever its name says; numpy arrays (recognised by their
``\\x93NUMPY`` magic) must not hold Python objects. Nothing is ever unpickled here.
"""

from __future__ import annotations

import io
import pickletools
import zipfile
from pathlib import Path

from vinet_lightning.artifacts.integrity import BundleError

__all__ = ["ALLOWED_GLOBALS", "PickleRefused", "check_no_pickle", "pickle_globals"]

_STORAGES = {
    f"{t}Storage"
    for t in (
        "Double",
        "Float",
        "Half",
        "BFloat16",
        "Long",
        "Int",
        "Short",
        "Char",
        "Byte",
        "Bool",
        "ComplexDouble",
        "ComplexFloat",
        "QInt8",
        "QUInt8",
        "QInt32",
    )
}
#: module -> names TorchScript archives may reference (besides ``__torch__.*`` class types)
ALLOWED_GLOBALS: dict[str, frozenset[str]] = {
    "torch": frozenset(_STORAGES),
    "torch._utils": frozenset({"_rebuild_tensor_v2", "_rebuild_qtensor"}),
    "collections": frozenset({"OrderedDict"}),
    "torch.jit._pickle": frozenset(
        {
            "build_intlist",
            "build_tensorlist",
            "build_doublelist",
            "build_boollist",
            "build_complexlist",
            "build_tensor_from_id",
            "restore_type_tag",
        }
    ),
}
_PICKLE_EXT = {".pkl", ".pickle", ".joblib", ".pck", ".dill"}
_STRING_OPS = {
    "STRING",
    "BINSTRING",
    "SHORT_BINSTRING",
    "UNICODE",
    "BINUNICODE",
    "SHORT_BINUNICODE",
    "BINUNICODE8",
}
# opcodes that call or look up something other than a plain global: never in TorchScript output
_REFUSED_OPS = {"EXT1", "EXT2", "EXT4"}


class PickleRefused(BundleError):
    """A pickle, or a pickle global, that bundles may not hold (names the file and entry)."""


def pickle_globals(data: bytes) -> list[str] | None:
    """The ``module.name`` globals a pickle stream references, or None when ``data`` does not
    parse as pickle opcodes from its first byte to a STOP (what ``pickle.load`` reads; bytes
    after the STOP are ignored, as the unpickler does). Any protocol, 0 to 5.

    ``STACK_GLOBAL`` takes its names from the strings pushed before it (directly or through the
    memo); one whose names cannot be resolved that way is reported as ``?.?`` (refused).
    """
    found: list[str] = []
    stack: list[object] = []  # strings, or None for anything else: enough for STACK_GLOBAL
    memo: dict[int, object] = {}
    try:
        for op, arg, _pos in pickletools.genops(io.BytesIO(data)):
            name = op.name
            if name in ("GLOBAL", "INST"):
                module, _, attr = str(arg).partition(" ")
                found.append(f"{module}.{attr}")
                stack.append(None)
            elif name == "STACK_GLOBAL":
                attr = stack.pop() if stack else None
                module = stack.pop() if stack else None
                ok = isinstance(attr, str) and isinstance(module, str)
                found.append(f"{module}.{attr}" if ok else "?.?")
                stack.append(None)
            elif name in _REFUSED_OPS:
                found.append(f"?.<{name} extension code {arg}>")
            elif name in _STRING_OPS:
                stack.append(arg.decode("latin-1") if isinstance(arg, bytes) else str(arg))
            elif name == "MEMOIZE":
                memo[len(memo)] = stack[-1] if stack else None
            elif name in ("PUT", "BINPUT", "LONG_BINPUT"):
                memo[int(arg)] = stack[-1] if stack else None
            elif name in ("GET", "BINGET", "LONG_BINGET"):
                stack.append(memo.get(int(arg)))
            elif name == "STOP":
                return found
            else:
                stack.append(None)  # a coarse model: only string pushes matter
    except (ValueError, EOFError, UnicodeDecodeError, KeyError, IndexError):
        return None
    return None  # ran out of bytes before a STOP: not a pickle stream


def _is_real_pickle(data: bytes) -> bool:
    """A pickle by intent, not by accident: a protocol 2-5 header, or opcodes up to a STOP
    that is the last byte (raw tensor bytes can parse as a short pickle by chance)."""
    if len(data) >= 2 and data[0] == 0x80 and 2 <= data[1] <= 5:
        return True
    if len(data) < 2 or data[-1:] != b".":
        return False
    try:
        ops = list(pickletools.genops(io.BytesIO(data)))
    except (ValueError, EOFError, UnicodeDecodeError):
        return False
    return ops[-1][2] == len(data) - 1


def _allowed(glob: str) -> bool:
    module, _, name = glob.rpartition(".")
    if module == "__torch__" or module.startswith("__torch__."):
        return True  # TorchScript class types, resolved by torch's type system, not imported
    return name in ALLOWED_GLOBALS.get(module, frozenset())


def _check_npy(data: bytes, where: str) -> None:
    import numpy as np

    fmt = np.lib.format
    fh = io.BytesIO(data)
    try:
        version = fmt.read_magic(fh)
        read = fmt.read_array_header_1_0 if version == (1, 0) else fmt.read_array_header_2_0
        _shape, _fortran, dtype = read(fh)
    except ValueError as exc:
        raise PickleRefused(f"{where}: a damaged numpy array header ({exc})") from None
    if dtype.hasobject:
        raise PickleRefused(
            f"{where}: a numpy array of Python objects (pickled); bundles hold no pickle"
        )


def _is_torchscript(names: list[str]) -> bool:
    """A TorchScript archive's layout: one top folder with code/, data.pkl and constants.pkl."""
    tops = {n.split("/", 1)[0] for n in names}
    return len(tops) == 1 and all(
        any(n == f"{t}/{leaf}" or n.startswith(f"{t}/{leaf}/") for n in names)
        for t in tops
        for leaf in ("code", "data.pkl", "constants.pkl")
    )


def check_no_pickle(path: Path, rel: str) -> None:
    """Refuse ``path`` (named ``rel`` in messages) if it is a pickle, holds object arrays, or is
    a zip any of whose entries is a pickle outside a TorchScript archive or references a global
    TorchScript does not write. Reads the file; never unpickles it."""
    if path.suffix.lower() in _PICKLE_EXT:
        raise PickleRefused(f"{rel}: a pickle file ({path.suffix}); bundles hold no pickle")
    data = path.read_bytes()
    if data[:6] == b"\x93NUMPY":
        _check_npy(data, rel)
        return
    if not zipfile.is_zipfile(io.BytesIO(data)):
        globs = pickle_globals(data)
        if globs is not None and (_is_real_pickle(data) or any(not _allowed(g) for g in globs)):
            raise PickleRefused(f"{rel}: a pickle stream; bundles hold no pickle")
        return
    try:
        zf = zipfile.ZipFile(io.BytesIO(data))
        names = zf.namelist()
        entries = [(n, zf.read(n)) for n in names if not n.endswith("/")]
    except (zipfile.BadZipFile, OSError, NotImplementedError, RuntimeError) as exc:
        raise PickleRefused(f"{rel}: an unreadable zip ({exc})") from None
    torchscript = _is_torchscript(names)
    for name, blob in entries:
        where = f"{rel}: entry {name}"
        if blob[:6] == b"\x93NUMPY":
            _check_npy(blob, where)
            continue
        globs = pickle_globals(blob)
        if globs is None:
            continue  # not a pickle (raw tensor bytes, code, JSON, ...)
        if not torchscript and _is_real_pickle(blob):
            raise PickleRefused(
                f"{rel}: a zip with pickled data ({name}) that is not a "
                "TorchScript archive (torch.save output?); bundles hold no "
                "pickle"
            )
        # in any zip, even where the bytes only parse as a pickle by chance: no foreign global
        bad = [g for g in globs if not _allowed(g)]
        if bad:
            raise PickleRefused(
                f"{where}: pickles the global {bad[0]}, which TorchScript does "
                "not write; refusing the file (nothing was loaded)"
            )
