"""``python -m vinet_lightning.sweep.analysis NAME [args]``: parse, then run the one analysis
NAME names (each module's ``add_arguments`` and ``run``; its docstring is the help)."""

from __future__ import annotations

import argparse
import sys
from types import ModuleType

from vinet_lightning.cli import user_errors_exit
from vinet_lightning.sweep.analysis import (
    baselines,
    borealtc,
    coupling_gain,
    diagnosis,
    frozen,
    fusion,
    imu_bands,
    modality_reliance,
    pairing_skew,
    probe,
    s1_diagnosis,
)

__all__ = ["ANALYSES", "build_parser", "main"]

#: NAME -> the module that parses and runs it, and its line in the help
ANALYSES: dict[str, tuple[ModuleType, str]] = {
    "coupling-gain": (coupling_gain, "fusion gain of the trained coupling studies, P1-P5"),
    "coupling-fusion": (fusion, "F1-F3 of sweeps/coupling_fusion.yaml from gain and reliance"),
    "coupling-frozen": (frozen, "frozen Lite0 features and linear heads per coupling dataset"),
    "coupling-diagnosis": (diagnosis, "material, physical, texture and Lite0 nearest terrains"),
    "coupling-probe": (probe, "training-free nearest-centroid check of the conditions"),
    "modality-reliance": (modality_reliance, "test accuracy with one branch silenced"),
    "s1-diagnosis": (s1_diagnosis, "why every model scores below the majority on catalog s1"),
    "pairing-skew": (pairing_skew, "a checkpoint on nearest against same_time samples"),
    "imu-bands": (imu_bands, "can the 30 Hz IMU tell the simulated terrains apart"),
    "baselines": (baselines, "VINet against IMU-only, image-only and SVM-PCA"),
    "borealtc": (borealtc, "BorealTC fold results: tables, confusions, the nested protocol"),
}
#: the analyses that pass the arguments they do not know on (to the training CLI)
PASS_ON = {"baselines"}


def build_parser() -> argparse.ArgumentParser:
    """One sub-command per analysis, its flags from the module's ``add_arguments``."""
    ap = argparse.ArgumentParser(
        prog="python -m vinet_lightning.sweep.analysis",
        description=__doc__.split("\n\n")[0],
    )
    sub = ap.add_subparsers(dest="name", required=True, metavar="NAME")
    for name, (module, line) in ANALYSES.items():
        p = sub.add_parser(
            name,
            help=line,
            description=module.__doc__,
            formatter_class=argparse.RawDescriptionHelpFormatter,
        )
        module.add_arguments(p)
    return ap


@user_errors_exit
def main(argv: list[str] | None = None) -> int:
    """Entry point; user mistakes print ``error: ...`` and exit 2."""
    ap = build_parser()
    args, extra = ap.parse_known_args(argv)
    if extra and args.name not in PASS_ON:
        ap.error(f"unrecognized arguments: {' '.join(extra)}")
    if args.name in PASS_ON:
        args.extra = extra
    return ANALYSES[args.name][0].run(args)


if __name__ == "__main__":
    sys.exit(main())
