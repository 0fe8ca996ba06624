"""Issue 19.2 in the benches: the modality-reliance analysis (sweep/analysis/modality_reliance.py)
reads checkpoints weights only (a crafted file is one clear error, nothing of it runs), and no
bench or library module loads a checkpoint with a full unpickle."""

from __future__ import annotations

import builtins
import re
import subprocess
import sys
from pathlib import Path

import pytest
import torch

from vinet_lightning.sweep.analysis.__main__ import main as analysis

ROOT = Path(__file__).resolve().parents[2]


class _Payload:
    """Unpickling this runs ``exec`` of a line that creates the marker file."""

    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def __reduce__(self):
        return (builtins.exec, (f"open({str(self.marker)!r}, 'w').write('ran')",))


def test_modality_reliance_refuses_a_crafted_checkpoint(tmp_path, capsys):
    marker = tmp_path / "marker"
    evil = tmp_path / "evil.ckpt"
    torch.save(
        {
            "state_dict": {},
            "vinet": {"net": {}, "class_names": ["a", "b"]},
            "VINetDataModule": {"imu_mean": [0.0], "imu_std": [1.0], "payload": _Payload(marker)},
        },
        evil,
    )
    # the payload is real: a full unpickle runs it
    code = f"import torch; torch.load({str(evil)!r}, weights_only=False)"
    subprocess.run([sys.executable, "-c", code], check=False, capture_output=True, timeout=120)
    assert marker.read_text() == "ran"
    marker.unlink()

    out = tmp_path / "reliance.json"
    with pytest.raises(SystemExit) as exc:
        analysis(["modality-reliance", str(evil), "--out", str(out)])
    err = capsys.readouterr().err
    assert exc.value.code == 2
    assert f"error: --ckpt {evil}: refused" in err and "nothing in it was run" in err
    assert "Traceback" not in err
    assert not marker.exists() and not out.exists()


def test_no_checkpoint_is_loaded_with_a_full_unpickle():
    """Every ``torch.load`` in src/ and bench/ passes ``weights_only=True`` (a full unpickle of a
    checkpoint runs whatever code the file holds)."""
    calls = []
    for path in sorted([*(ROOT / "src").rglob("*.py"), *(ROOT / "bench").glob("*.py")]):
        text = path.read_text()
        for m in re.finditer(r"torch\.load\(", text):
            depth, i = 1, m.end()
            while depth and i < len(text):
                depth += {"(": 1, ")": -1}.get(text[i], 0)
                i += 1
            calls.append((path.relative_to(ROOT), text[m.start() : i]))
    assert calls, "no torch.load found: the scan is broken"
    unsafe = [f"{p}: {c}" for p, c in calls if not re.search(r"weights_only\s*=\s*True", c)]
    assert not unsafe, "torch.load without weights_only=True:\n" + "\n".join(unsafe)
