"""The robot bundle's size, per file and in total (issue 20's aim: the demo bundle <= 40 MB).

Reads a built bundle (``--bundle DIR``), or builds one first (``--ckpt`` + ``--controllers``
[+ ``--data``], passed on to ``python -m vinet_lightning.deploy``; ``--formats`` as there, the
default TorchScript only), prints every file's size, the totals by part (perception model,
parity data, controllers, compiled NMPC, manifest/checksums) and the tar.gz, and writes
bench/results/bundle_size.json with provenance. Sizes are in MB = 10^6 bytes.

    python bench/bench_bundle_size.py --ckpt out/demo_final/runs/cls5/checkpoints/best.ckpt \\
        --controllers out/demo_final/controllers --data out/demo_final/logs --out-dir /tmp/b
    python bench/bench_bundle_size.py --bundle dist/vinet-v2
"""

from __future__ import annotations

import sys
from pathlib import Path

import _common as bc

AIM_MB = 40.0
PARTS = {"perception/model": "perception model", "perception/": "parity data",
         "controllers/": "controllers", "nmpc/": "compiled NMPC"}  # fmt: skip


def _part(rel: str) -> str:
    return next((v for k, v in PARTS.items() if rel.startswith(k)), "manifest, checksums")


def main() -> int:
    ap = bc.parser(__doc__, "bench/results/bundle_size.json")
    ap.add_argument("--bundle", help="a built bundle folder")
    ap.add_argument("--ckpt", help="build one from this checkpoint first")
    ap.add_argument("--controllers", help="with --ckpt: the controller folder (nav fit --out)")
    ap.add_argument("--data", nargs="+", help="with --ckpt: logs for the parity samples")
    ap.add_argument("--formats", nargs="+", default=["torchscript"], help="with --ckpt")
    ap.add_argument("--out-dir", default="dist", help="with --ckpt: where the bundle goes")
    args = ap.parse_args()
    if bool(args.bundle) == bool(args.ckpt):
        ap.error("give --bundle DIR or --ckpt FILE (with --controllers)")

    from vinet_lightning.artifacts.bundle import load_bundle

    build = None
    if args.ckpt:
        from vinet_lightning.deploy.__main__ import main as deploy

        argv = ["--ckpt", args.ckpt, "--controllers", args.controllers, "--out", args.out_dir]
        argv += ["--formats", *args.formats, "--force", *(["--data", *args.data] * bool(args.data))]
        if deploy(argv) != 0:
            return 1
        root = Path(args.out_dir) / Path(args.ckpt).stem
        build = {"command": "python -m vinet_lightning.deploy " + " ".join(argv)}
    else:
        root = Path(args.bundle)
    man = load_bundle(root).manifest  # checked, typed (an older schema migrated)
    files = bc.file_sizes(root)
    parts: dict[str, int] = {}
    for rel, n in files.items():
        parts[_part(rel)] = parts.get(_part(rel), 0) + n
    total = sum(files.values())
    tarball = root.with_name(root.name + ".tar.gz")
    tar_bytes = tarball.stat().st_size if tarball.is_file() else None
    met = total / 1e6 <= AIM_MB
    w = max(map(len, files))
    rows = [*files.items(), ("", 0), *sorted(parts.items(), key=lambda kv: -kv[1])]
    rows += [("total (folder)", total)] + [(tarball.name, tar_bytes)] * (tar_bytes is not None)
    for rel, n in rows:
        print(f"{rel:<{w}} {n / 1e6:>9.3f} MB" if rel else "")
    print(f"aim <= {AIM_MB:g} MB: {'met' if met else 'NOT met'}")
    out = {
        "bundle": str(root),
        "schema": man.schema,
        "formats": sorted(man.formats),
        "parity_samples": man.parity.get("samples"),
        "nmpc_compiled": man.nmpc_compiled is not None,
        "files_bytes": files,
        "parts_bytes": parts,
        "total_bytes": total,
        "total_mb": total / 1e6,
        "tarball_bytes": tar_bytes,
        "aim_mb": AIM_MB,
        "aim_met": met,
        "build": build,
    }
    bc.write(args.out, out, args=args, data=[args.ckpt] if args.ckpt else None)
    return 0


if __name__ == "__main__":
    sys.exit(main())
