"""Reader throughput, and what it keeps of a damaged log (issue 9).

Throughput on an intact multi-chunk log: ``read_log`` against the ``mcap`` library's indexed
reader, raw and with the ROS 2 decoder; MB/s and messages/s, best of ``--rounds``. Damage: over
the issue's 10 cases (6 bit flips, a zeroed 4 KiB block, 3 truncations, at ``--seed``'s random
offsets), the share of the log's messages kept and those invented (must be 0), on logs recorded
with 4 MiB chunks and with the recorder's default, and with ``--baseline-rev`` also for the
reader of that git revision (that every message of an untouched chunk is kept:
tests/logs/test_damage.py).

    python bench/bench_reader.py                       # records two 16 s logs in a temp dir
    python bench/bench_reader.py --log out/x.mcap      # one given log instead
    python bench/bench_reader.py --baseline-rev HEAD   # also the committed reader

Prints the figures and writes bench/results/bench_reader.json.
"""

from __future__ import annotations

import importlib.util
import io
import platform
import subprocess
import sys
import tempfile
import warnings
from collections import Counter
from pathlib import Path

import numpy as np

import _common as bc


def _record(path: Path, chunk_size: int | None) -> Path:
    from vinet_lightning.sim.recorder import RecorderSettings, record

    record(
        "concrete",
        path,
        duration_s=16.0,
        seed=1,
        driver="wander",
        settings=RecorderSettings(chunk_size=chunk_size),
    )
    return path


def _truth(data: bytes) -> Counter:
    """Every message of the intact log, as the ``mcap`` library reads it (ground truth)."""
    from mcap.reader import make_reader

    msgs = make_reader(io.BytesIO(data)).iter_messages(log_time_order=False)
    return Counter((c.topic, m.log_time, bytes(m.data)) for _, c, m in msgs)


def _cases(data: bytes, seed: int) -> list[tuple[str, bytes]]:
    """(name, damaged bytes): the issue's 10 cases, at offsets drawn with ``seed``."""
    rng = np.random.default_rng(seed)
    n, out = len(data), []
    for k in range(6):
        at, b = int(rng.integers(0, n)), bytearray(data)
        b[at] ^= 1 << int(rng.integers(0, 8))
        out.append((f"flip{k}@{at}", bytes(b)))
    at, b = int(rng.integers(0, n - 4096)), bytearray(data)
    b[at : at + 4096] = bytes(4096)
    out.append((f"zero4k@{at}", bytes(b)))
    for k in range(3):
        at = int(rng.integers(1, n))
        out.append((f"cut{k}@{at}", data[:at]))
    return out


def _kept(read, path: Path) -> Counter:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            log = read(path)
        except Exception:  # a reader that gives up keeps nothing
            return Counter()
    return Counter((topic, t, bytes(p)) for topic, msgs in log.raw.items() for t, p in msgs)


def keep_rate(path: Path, readers: dict, seed: int, tmp: Path) -> dict:
    """Messages each reader keeps of the log over the 10 damage cases, and invents (must be 0)."""
    data = path.read_bytes()
    everything = _truth(data)
    res: dict = {"messages": sum(everything.values()), "cases": []}
    totals = {name: Counter() for name in readers}
    for name, bad in _cases(data, seed):
        (tmp / "damaged.mcap").write_bytes(bad)
        row = {"case": name}
        for rname, read in readers.items():
            kept = _kept(read, tmp / "damaged.mcap")
            row[rname] = {"kept": sum(kept.values()), "invented": sum((kept - everything).values())}
            totals[rname].update(row[rname])
        res["cases"].append(row)
    res["total"] = {
        r: {
            "kept_all": t["kept"],
            "share_of_log_kept": t["kept"] / (10 * res["messages"]),
            "invented": t["invented"],
        }
        for r, t in totals.items()
    }
    return res


def _count(read, path: Path) -> int:
    """Messages ``read`` (a ``read_log``) gives of the log, its warnings silenced."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return sum(len(v) for v in read(path).times.values())


def _mcap_count(path: Path, decoded: bool) -> int:
    """Messages the ``mcap`` library's reader gives, raw or through the ROS 2 decoder."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    with path.open("rb") as fh:
        r = make_reader(fh, decoder_factories=[DecoderFactory()] if decoded else ())
        it = r.iter_decoded_messages if decoded else r.iter_messages
        return sum(1 for _ in it(log_time_order=False))


def throughput(path: Path, rounds: int, baseline=None) -> dict:
    from vinet_lightning.logs.reader import read_log

    runs = {"read_log": (_count, (read_log, path), rounds)}
    if baseline is not None:
        runs["read_log_baseline"] = (_count, (baseline, path), rounds)
    runs["mcap_iter_messages"] = (_mcap_count, (path, False), rounds)
    runs["mcap_iter_decoded_messages"] = (_mcap_count, (path, True), max(1, rounds // 2))
    out = {}
    for name, (fn, fn_args, n_rounds) in runs.items():
        n, best = fn(*fn_args), bc.best_of(fn, n_rounds, 1, fn_args)
        out[name] = {"s": best, "messages": n, "MB_per_s": path.stat().st_size / best / 1e6}
        out[name]["messages_per_s"] = n / best
    return out


def _baseline_reader(rev: str):
    """``read_log`` of the reader at git revision ``rev`` (before/after figures)."""
    cmd = ["git", "show", f"{rev}:src/vinet_lightning/logs/reader.py"]
    src = subprocess.run(cmd, capture_output=True, text=True, check=True).stdout
    tmp = Path(tempfile.mkdtemp()) / "reader_baseline.py"
    tmp.write_text(src)
    spec = importlib.util.spec_from_file_location("reader_baseline", tmp)
    mod = importlib.util.module_from_spec(spec)
    sys.modules["reader_baseline"] = mod  # (dataclasses look their module up)
    spec.loader.exec_module(mod)
    return mod.read_log


def main() -> int:
    ap = bc.parser(__doc__, "bench/results/bench_reader.json")
    ap.add_argument("--log", help="an intact multi-chunk .mcap log (default: record two)")
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--seed", type=int, default=0, help="damage offsets")
    ap.add_argument("--baseline-rev", help="also the reader at this git revision")
    args = ap.parse_args()

    from vinet_lightning.logs.reader import read_log

    readers = {"read_log": read_log}
    if args.baseline_rev:
        readers[f"read_log@{args.baseline_rev}"] = _baseline_reader(args.baseline_rev)
    tmp = Path(tempfile.mkdtemp(prefix="bench_reader_"))
    if args.log:
        logs = {"given": Path(args.log)}
    else:
        logs = {
            "chunk_4MiB": _record(tmp / "c4.mcap", 4 << 20),
            "chunk_default": _record(tmp / "c1.mcap", None),
        }
    result: dict = {"python": sys.version.split()[0], "machine": platform.machine()}
    result.update(rounds=args.rounds, seed=args.seed, logs={})
    for name, path in logs.items():
        size = path.stat().st_size
        thr = throughput(path, args.rounds, readers.get(f"read_log@{args.baseline_rev}"))
        kr = keep_rate(path, readers, args.seed, tmp)
        result["logs"][name] = {"path": str(path), "bytes": size, "throughput": thr, "damage": kr}
        print(f"{name}: {size / 1e6:.1f} MB, {kr['messages']} messages")
        for r, v in [*thr.items(), *kr["total"].items()]:
            bc.show(f"  {r}", v)
    data = {n: p for n, p in logs.items() if n == "given"} or None  # recorded logs: by seed
    bc.write(args.out, result, args=args, seed=args.seed, data=data)
    return 0


if __name__ == "__main__":
    sys.exit(main())
