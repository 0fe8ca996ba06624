"""How large a simulated dataset is: logs, simulated seconds and camera frames per kind.

``--dataset DIR`` (a ``sim dataset --out DIR``): the counts its ``dataset.json`` holds per log,
the logs' bytes, and ``plan_matches``: whether its profile's plan agrees, log by log.
``--profile NAME`` (not recorded here): the counts its plan gives, computed as the recorder
computes them (``sim.dataset.plan_logs``, ``sim.sensors.frame_indices``).

    python bench/bench_dataset_size.py --dataset out/demo/logs --profile default

Writes bench/results/dataset_size.json (provenance: commit, time, arguments, the dataset.json).
"""

from __future__ import annotations

import json
import sys
from collections import defaultdict
from pathlib import Path

import _common as bc

FIELDS = ("path", "kind", "duration_s", "frames")  # what dataset.json says of each log


def planned(profile: str) -> dict:
    """Per-log counts of ``profile``'s plan: path, kind, duration and camera frames."""
    from vinet_lightning.sim.dataset import load_profile, plan_logs
    from vinet_lightning.sim.robot import load_robot
    from vinet_lightning.sim.sensors import frame_indices

    prof, robot = load_profile(profile), load_robot()
    rates = robot.rates
    logs = []
    for s in plan_logs(prof):
        n_steps = round(s.duration_s * rates.physics_hz)  # as Simulator.run steps
        frames = len(frame_indices(n_steps / rates.physics_hz, n_steps + 1, robot))
        row = {"path": s.rel_path, "kind": s.kind, "duration_s": s.duration_s}
        logs.append({**row, "frames": frames if s.camera else 0})
    return {"profile": prof.name, "source": "plan (not recorded)", **summarise(logs)}


def summarise(logs: list[dict]) -> dict:
    """Totals and per-kind counts of logs, simulated seconds and frames."""
    kinds: dict[str, dict] = defaultdict(lambda: {"logs": 0, "sim_s": 0.0, "frames": 0})
    for lg in logs:
        k = kinds[lg["kind"]]
        k["logs"] += 1
        k["sim_s"] = round(k["sim_s"] + float(lg["duration_s"]), 3)
        k["frames"] += int(lg.get("frames", 0))
    return {
        "logs": len(logs),
        "sim_s": round(sum(float(lg["duration_s"]) for lg in logs), 3),
        "frames": sum(int(lg.get("frames", 0)) for lg in logs),
        "by_kind": dict(sorted(kinds.items())),
        "per_log": [{k: lg[k] for k in FIELDS} for lg in logs],
    }


def recorded(root: Path) -> dict:
    """Counts from a recorded dataset's ``dataset.json``, its bytes, and its plan's agreement."""
    from vinet_lightning.errors import UserError

    man_path = root / "dataset.json"
    if not man_path.is_file():
        raise UserError(f"{man_path}: missing; is {root} a `sim dataset --out` folder?")
    try:
        man = json.loads(man_path.read_text("utf-8"))
        logs = man["logs"]
        bad = [f"logs[{i}].{k}" for i, lg in enumerate(logs) for k in FIELDS if k not in lg]
        if bad:
            raise KeyError(bad[0])
    except (ValueError, KeyError, TypeError) as exc:
        raise UserError(f"{man_path}: not a sim dataset manifest ({exc})") from None
    out = {"profile": man.get("profile"), "source": "dataset.json (recorded)", **summarise(logs)}
    have = [root / lg["path"] for lg in logs if (root / lg["path"]).is_file()]
    out["bytes"] = sum(p.stat().st_size for p in have)
    out["missing_logs"] = [lg["path"] for lg in logs if root / lg["path"] not in have]
    if man.get("profile"):
        try:
            plan = planned(man["profile"])
        except UserError as exc:
            out["plan_matches"] = None
            out["plan_error"] = str(exc)
        else:
            key = [(lg["path"], lg["frames"]) for lg in plan["per_log"]]
            out["plan_matches"] = key == [(lg["path"], lg["frames"]) for lg in out["per_log"]]
            out["plan_frames"] = plan["frames"]
    return out


def main(argv: list[str] | None = None) -> int:
    ap = bc.parser(__doc__, "bench/results/dataset_size.json")
    ap.add_argument("--dataset", nargs="*", default=[], help="recorded dataset folders")
    ap.add_argument("--profile", nargs="*", default=[], help="profiles to plan (not recorded)")
    args = ap.parse_args(argv)
    if not args.dataset and not args.profile:
        ap.error("give --dataset DIR and/or --profile NAME")

    from vinet_lightning.errors import UserError

    res: dict = {"recorded": {}, "planned": {}}
    try:
        for d in args.dataset:
            res["recorded"][d] = recorded(Path(d))
        for p in args.profile:
            res["planned"][p] = planned(p)
    except UserError as exc:
        return bc.error(str(exc))
    for group in ("recorded", "planned"):
        for name, r in res[group].items():
            bc.show(f"{group} {name}", {k: v for k, v in r.items() if k != "per_log"})
    data = [Path(d) / "dataset.json" for d in args.dataset] or None
    bc.write(args.out, res, args=args, data=data)
    return 0


if __name__ == "__main__":
    sys.exit(main())
