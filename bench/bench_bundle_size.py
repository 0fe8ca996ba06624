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

import argparse
import sys
from pathlib import Path

AIM_MB = 40.0


def _part(rel: str) -> str:
    if rel.startswith("perception/model"):
        return "perception model"
    if rel.startswith("perception/"):
        return "parity data"
    if rel.startswith("controllers/"):
        return "controllers"
    if rel.startswith("nmpc/"):
        return "compiled NMPC"
    return "manifest, checksums"


def main() -> int:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--bundle", help="a built bundle folder")
    ap.add_argument("--ckpt", help="build one from this checkpoint first")
    ap.add_argument("--controllers", help="with --ckpt: the controller folder (nav fit --out)")
    ap.add_argument("--data", nargs="+", help="with --ckpt: logs for the parity samples")
    ap.add_argument("--formats", nargs="+", default=["torchscript"], help="with --ckpt")
    ap.add_argument("--out-dir", default="dist", help="with --ckpt: where the bundle goes")
    ap.add_argument("--out", default="bench/results/bundle_size.json")
    args = ap.parse_args()
    if bool(args.bundle) == bool(args.ckpt):
        ap.error("give --bundle DIR or --ckpt FILE (with --controllers)")

    from vinet_lightning.artifacts.bundle import load_bundle
    from vinet_lightning.provenance import write_result

    build = None
    if args.ckpt:
        from vinet_lightning.deploy.__main__ import main as deploy

        argv = [
            "--ckpt",
            args.ckpt,
            "--controllers",
            args.controllers,
            "--out",
            args.out_dir,
            "--formats",
            *args.formats,
            "--force",
        ]
        if args.data:
            argv += ["--data", *args.data]
        if deploy(argv) != 0:
            return 1
        root = Path(args.out_dir) / Path(args.ckpt).stem
        build = {"command": "python -m vinet_lightning.deploy " + " ".join(argv)}
    else:
        root = Path(args.bundle)
    man = load_bundle(root).manifest  # checked, typed (an older schema migrated)
    files = {
        p.relative_to(root).as_posix(): p.stat().st_size
        for p in sorted(root.rglob("*"))
        if p.is_file()
    }
    parts: dict[str, int] = {}
    for rel, n in files.items():
        parts[_part(rel)] = parts.get(_part(rel), 0) + n
    total = sum(files.values())
    tarball = root.with_name(root.name + ".tar.gz")
    tar_bytes = tarball.stat().st_size if tarball.is_file() else None
    w = max(map(len, files))
    for rel, n in files.items():
        print(f"{rel:<{w}} {n / 1e6:>9.3f} MB")
    print()
    for k, n in sorted(parts.items(), key=lambda kv: -kv[1]):
        print(f"{k:<{w}} {n / 1e6:>9.3f} MB")
    print(
        f"{'total (folder)':<{w}} {total / 1e6:>9.3f} MB  (aim <= {AIM_MB:g} MB: "
        f"{'met' if total / 1e6 <= AIM_MB else 'NOT met'})"
    )
    if tar_bytes is not None:
        print(f"{tarball.name:<{w}} {tar_bytes / 1e6:>9.3f} MB")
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
        "aim_met": total / 1e6 <= AIM_MB,
        "build": build,
    }
    write_result(args.out, out, args=args, data=[args.ckpt] if args.ckpt else None)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
