"""Command line of the simulated terrain world: record one log, a dataset, or summarise them."""

from __future__ import annotations

import argparse

__all__ = ["EPILOG", "build_parser"]

EPILOG = """\
examples:
  python -m vinet_lightning.sim record --world grass --duration 30 --seed 1 --out out/grass.mcap
  python -m vinet_lightning.sim record --world transition --driver track:figure8 --out out/t.mcap
  python -m vinet_lightning.sim record --world mulch --driver excite --no-camera --out out/x.mcap
  python -m vinet_lightning.sim dataset --profile demo --out out/sim_demo --workers 2
  python -m vinet_lightning.sim dataset --profile demo --coupling permuted --out out/sim_perm
  python -m vinet_lightning.sim catalog --seed 3 --known 5 --unknown 6   # -> conf/terrains/sampled_s3.yaml
  python -m vinet_lightning.sim summary out/sim_demo
  python -m vinet_lightning.sim list

worlds: a file in conf/sim/worlds/ (transition, patchwork, mulch_soil_artificial_grass, ...),
a single-terrain field `field_<terrain>` (or just the terrain name), or a path to a .yaml.
Logs are ROS 2 MCAP (topics: docs/architecture.md, "File formats"); same seed -> same messages.
"""


def build_parser() -> argparse.ArgumentParser:
    """The command line of ``python -m vinet_lightning.sim``; its help is this module's docstring."""
    p = argparse.ArgumentParser(
        prog="python -m vinet_lightning.sim",
        description=__doc__,
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    sub = p.add_subparsers(
        dest="cmd", required=True, metavar="{record,dataset,catalog,summary,list}"
    )

    r = sub.add_parser(
        "record",
        help="simulate one world and write one MCAP log",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    r.add_argument(
        "--world",
        required=True,
        help="world name, field_<terrain>, a terrain name, or a path to a world .yaml",
    )
    r.add_argument("--duration", type=float, default=30.0, help="simulated seconds")
    r.add_argument("--seed", type=int, default=0, help="random seed (same seed -> same log)")
    r.add_argument(
        "--driver",
        default="wander",
        help="wander (random cmd_vel, perception), excite (random PWM, GP data), "
        "zero, or track:{line,circle,figure8,sine} (pure pursuit from the start)",
    )
    r.add_argument(
        "--kind",
        choices=["perception", "excitation", "tracking"],
        default=None,
        help="metadata kind (default: from the driver)",
    )
    r.add_argument("--out", required=True, help="output .mcap path")
    r.add_argument("--no-camera", action="store_true", help="skip camera frames (much faster)")
    r.add_argument("--no-imu", action="store_true", help="skip the IMU topic")
    r.add_argument("--force", action="store_true", help="overwrite an existing output")
    r.add_argument("--quiet", action="store_true", help="no progress bar")

    d = sub.add_parser(
        "dataset",
        help="record a dataset profile (many logs) in parallel",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    d.add_argument(
        "--profile",
        default="default",
        help="profile in conf/sim/datasets/ (default = paper-sized, demo = small, "
        "test = tiny) or a path to a profile .yaml",
    )
    d.add_argument(
        "--out", required=True, help="output folder (dataset.json + perception/, excitation/ logs)"
    )
    d.add_argument("--workers", type=int, default=1, help="parallel worker processes")
    d.add_argument(
        "--coupling",
        choices=["authored", "material", "permuted"],
        default=None,
        help="look vs mechanics (default: the profile's): authored = conf/sim/terrains.yaml, "
        "material = both from the material (look mixed with an independent draw by --rho), "
        "permuted = looks shuffled among the terrains",
    )
    d.add_argument("--rho", type=float, default=None, help="with material: coupling in [0, 1]")
    d.add_argument(
        "--appearance",
        choices=["fixed", "per_log"],
        default=None,
        help="per_log: hue, wetness and brightness of every terrain vary from log to log",
    )
    d.add_argument(
        "--catalog", default=None, help="terrain catalog for the profile's `terrains_from` groups"
    )
    d.add_argument("--seed", type=int, default=None, help="base seed (default: the profile's)")
    d.add_argument("--force", action="store_true", help="replace an existing output folder")
    d.add_argument("--quiet", action="store_true", help="no progress bar")

    c = sub.add_parser(
        "catalog",
        help="draw a terrain catalog of materials from the prior (conf/sim/materials.yaml)",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    c.add_argument("--seed", type=int, required=True, help="same seed -> same catalog")
    c.add_argument("--known", type=int, default=5, help="known terrains (distinct structures)")
    c.add_argument("--unknown", type=int, default=6, help="unknown terrains")
    c.add_argument("--name", default=None, help="catalog name (default sampled_s<seed>)")
    c.add_argument(
        "--conf", default=None, help="configuration folder to write into (default: conf/)"
    )
    c.add_argument("--force", action="store_true", help="replace an existing catalog")

    s = sub.add_parser("summary", help="print what a dataset folder or log contains")
    s.add_argument("target", help="dataset folder, folder of .mcap logs, or one .mcap log")

    sub.add_parser("list", help="list terrains, worlds, drivers and dataset profiles")
    return p
