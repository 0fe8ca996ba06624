"""What ``gp.pt`` (the terrain GP as TorchScript) weighs and how far it is from the fitted GP,
per variance option of ``deploy build --gp-torchscript --gp-variance none|float32|lowrank``.

Each controller's fitted GP (``gp.json`` + ``gp.npz`` of a ``nav fit`` folder) is exported per
option through the project's ``export_torchscript`` (which checks it against the float64 GP and
refuses a low-rank variance beyond its tolerance: recorded with its error and figures); also
each controller's files' sizes. Bytes, and MB = 10^6 bytes.

    python bench/bench_gp_export.py --controllers out/demo_final/controllers --terrains m_mulch m_soil

Writes bench/results/gp_export.json (provenance: commit, time, load, arguments, the GP's files).
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import _common as bc

# (label, gp_export variance, rank): the deploy CLI's --gp-variance names; lowrank per --ranks
OPTIONS = (("none", "none", 0), ("float32", "exact", 0))


def export_figures(ctl_dir: Path, ranks: tuple[int, ...] = (128, 64)) -> dict:
    """Size and parity figures of gp.pt per variance option for the controller in ``ctl_dir``."""
    from vinet_lightning.control.gp_export import export_torchscript, gp_parity, torch_gp_module
    from vinet_lightning.control.terrain_gp import TerrainGP
    from vinet_lightning.errors import UserError

    gp = TerrainGP.load(ctl_dir)
    options = [*OPTIONS, *((f"lowrank-{r}", "lowrank", r) for r in ranks)]
    rows = []
    with tempfile.TemporaryDirectory(prefix="bench-gp-") as td:
        for label, variance, rank in options:
            path = Path(td) / f"{label}.pt"
            row: dict = {"option": label, "variance": variance, **({"rank": rank} if rank else {})}
            try:
                row.update(export_torchscript(gp, path, variance, rank or 128))
                row["bytes"] = path.stat().st_size
                row["MB"] = round(row["bytes"] / 1e6, 4)
            except UserError as exc:
                row["refused"] = str(exc)
                row.update(gp_parity(gp, torch_gp_module(gp, variance, rank, "float32"),
                                     variance, "float32"))  # fmt: skip
            rows.append(row)
    shipped = {p.name: p.stat().st_size for p in sorted(ctl_dir.iterdir()) if p.is_file()}
    return {
        "terrain": gp.terrain,
        "pairs": int(gp.left.x.shape[0]),
        "options": rows,
        "controller_files_bytes": shipped,
    }


def main(argv: list[str] | None = None) -> int:
    ap = bc.parser(__doc__, "bench/results/gp_export.json")
    ap.add_argument("--controllers", required=True, help="a nav fit folder")
    ap.add_argument("--terrains", nargs="+", required=True, help="some of its controllers")
    ap.add_argument("--ranks", type=int, nargs="+", default=[128, 64], help="lowrank ranks")
    args = ap.parse_args(argv)

    from vinet_lightning.errors import UserError

    root = Path(args.controllers)
    dirs = [root / t for t in args.terrains]
    for d in dirs:
        if not d.is_dir():
            have = sorted(p.name for p in root.glob("*") if p.is_dir())
            holds = ", ".join(have) or "no controllers"
            return bc.error(f"{d}: no such controller (--terrains); {root} holds {holds}")
    try:
        results = [export_figures(d, tuple(args.ranks)) for d in dirs]
    except UserError as exc:
        return bc.error(str(exc))
    for res in results:
        print(f"{res['terrain']}: {res['pairs']} training pairs")
        for r in res["options"]:
            bc.show(
                f"  {r['option']}", {k: v for k, v in r.items() if k not in ("option", "refused")}
            )
        bc.show("  controller files (bytes)", res["controller_files_bytes"])
    data = [f for d in dirs for f in (d / "gp.json", d / "gp.npz")]
    bc.write(args.out, {"controllers": results}, args=args, data=data)
    return 0


if __name__ == "__main__":
    sys.exit(main())
