"""Preprocessing speed: camera frames per second through `prepare` vs the JPEG-decode floor.

The floor is the rate at which the same cores fully decode the same JPEG frames (cv2.imdecode,
one thread per process, ``--workers`` processes), the least any preprocessing must spend per
frame. The ratio prepare / decode is the figure of merit (issue 3 aims at >= 0.7). On a
shared machine wall times swing with the other jobs; the CPU-time ratio (decode CPU / prepare
CPU, parent and worker processes, user + sys) is steadier and is printed too.

    python bench/bench_data_prepare.py out/sim_default --workers 2

Prints the figures and writes bench/results/data_prepare.json.
"""

from __future__ import annotations

import os
import platform
import sys
import tempfile
import warnings
from concurrent.futures import ProcessPoolExecutor

import _common as bc


def _jpegs(log: str) -> list[bytes]:
    from vinet_lightning.logs.reader import read_log
    from vinet_lightning.logs.topics import load_topic_map

    topic = load_topic_map("default").image
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        data = read_log(log, {topic})
    return [bytes(m.data) for _, m in data.messages.get(topic, [])]


def _decode_all(blobs: list[bytes]) -> int:
    import cv2
    import numpy as np

    cv2.setNumThreads(1)
    for b in blobs:
        img = cv2.imdecode(np.frombuffer(b, np.uint8), cv2.IMREAD_COLOR)
        assert img is not None
    return len(blobs)


def main() -> int:
    ap = bc.parser(__doc__, "bench/results/data_prepare.json")
    ap.add_argument("dataset", nargs="?", default="out/sim_default")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--logs", type=int, default=0, help="use only the first N camera logs (0: all)")
    ap.add_argument("--rounds", type=int, default=2, help="alternating rounds; best of each kept")
    args = ap.parse_args()

    import multiprocessing as mp

    from vinet_lightning.data.cache import build_cache
    from vinet_lightning.logs.reader import find_logs
    from vinet_lightning.preprocess.settings import load_prep_config

    logs = [str(p) for p in find_logs(args.dataset)]
    per_log = {lg: _jpegs(lg) for lg in logs}
    cam_logs = [lg for lg in logs if per_log[lg]]
    if args.logs:
        cam_logs = cam_logs[: args.logs]
    frames = sum(len(per_log[lg]) for lg in cam_logs)
    if not frames:
        return bc.error(f"no camera frames in {args.dataset}")
    ctx = mp.get_context("fork")
    # the machine may be shared: alternate the two measurements and keep the best of each
    t_dec, t_prep, t_rerun, c_dec, c_prep = [], [], [], [], []

    def decode() -> int:
        with ProcessPoolExecutor(args.workers, mp_context=ctx) as ex:  # reaped: CPU counted
            return sum(ex.map(_decode_all, [per_log[lg] for lg in cam_logs]))

    for _ in range(args.rounds):
        n, t, c = bc.timed_cpu(decode)
        assert n == frames
        t_dec.append(t), c_dec.append(c)
        with tempfile.TemporaryDirectory() as tmp:
            cfg = load_prep_config(cache_dir=tmp, workers=args.workers)
            cs, t, c = bc.timed_cpu(build_cache, cam_logs, cfg, progress=False)
            t_prep.append(t), c_prep.append(c)
            again, t = bc.timed(build_cache, cam_logs, cfg, progress=False)
            t_rerun.append(t)
        assert again.built == 0
    walls = {"decode": min(t_dec), "prepare": min(t_prep)}
    cpus = {"decode": min(c_dec), "prepare": min(c_prep)}
    res = {"dataset": args.dataset, "logs": len(cam_logs), "frames": frames}
    res["samples"] = sum(int(e.meta["samples"]) for e in cs.entries)
    res.update(workers=args.workers, rounds_best_of=args.rounds, cpu_count=os.cpu_count())
    res["load_avg_1min"] = os.getloadavg()[0]
    for k, t in walls.items():
        res.update({f"{k}_s": round(t, 3), f"{k}_frames_per_s": round(frames / t, 1)})
    res["ratio_prepare_to_decode"] = round(walls["decode"] / walls["prepare"], 3)
    res["unchanged_rerun_s"] = round(min(t_rerun), 3)
    res.update({f"{k}_cpu_s": round(c, 3) for k, c in cpus.items()})
    res.update({f"{k}_cpu_ms_per_frame": round(c / frames * 1e3, 3) for k, c in cpus.items()})
    res["ratio_cpu_decode_to_prepare"] = round(cpus["decode"] / cpus["prepare"], 3)
    res.update(python=platform.python_version(), command=bc.command())
    bc.show("prepare", res)
    bc.write(args.out, res, args=args, data=[str(lg) for lg in cam_logs])
    return 0


if __name__ == "__main__":
    sys.exit(main())
