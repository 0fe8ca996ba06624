"""Navigation experiments: fit per-terrain controllers, derive eq. (1) labels, drive courses.

fit       one GP + NMPC controller per known terrain, from excitation logs ({S, u} pairs from
          /cmd_pwm and /odom) or from fresh simulated excitation runs
label     eq. (1): every known controller tracks the same references on each unknown terrain
          (simulator, or tracking logs with --logs); the least-RMSE controller is the terrain's
          navigation label. Writes a label table (conf/labels/sim_eq1.yaml) with the RMSE
          evidence and prints it next to the paper's mapping
navigate  a closed-loop course (conf/sim/courses/): adaptive scheduling on oracle predictions,
          with and without debouncing, and with --ckpt on VINet's predictions from the simulated
          camera and IMU, against single-terrain baselines; prints the tracking table (lateral
          and overall RMSE, mean ± std over runs), saves a PNG and a JSON
"""

from __future__ import annotations

import argparse

__all__ = ["EPILOG", "build_parser"]

EPILOG = """\
examples (demo size, about 2 minutes on 2 cores):
  python -m vinet_lightning.nav fit --logs out/demo/logs --out out/demo/controllers \\
      --hyperopt-points 200 --restarts 0 --force
  python -m vinet_lightning.nav label --controllers out/demo/controllers \\
      --references circle lane_change --out out/demo/sim_eq1.yaml --force
  python -m vinet_lightning.nav navigate --controllers out/demo/controllers \\
      --labels out/demo/sim_eq1.yaml --references slalom --seeds 0 --out-dir out/demo/nav --force

full size (the paper's setting; about 3 + 5 + 3 minutes on 2 cores):
  python -m vinet_lightning.nav fit --out out/controllers --force        # 80 s excitation each
  python -m vinet_lightning.nav fit --logs out/sim_default --out out/controllers --force  # or logs
  python -m vinet_lightning.nav label --controllers out/controllers --force   # -> conf/labels/sim_eq1.yaml
  python -m vinet_lightning.nav navigate --controllers out/controllers --baselines all --force
  python -m vinet_lightning.nav navigate --controllers out/controllers \\
      --ckpt runs/cls5/checkpoints/best.ckpt --force        # + adaptive (VINet) in the loop
"""


def build_parser() -> argparse.ArgumentParser:
    """The command line of ``python -m vinet_lightning.nav``; its help is this module's docstring."""
    p = argparse.ArgumentParser(
        prog="python -m vinet_lightning.nav",
        description=__doc__,
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    sub = p.add_subparsers(dest="cmd", required=True, metavar="{fit,label,navigate}")
    fmt = argparse.ArgumentDefaultsHelpFormatter

    f = sub.add_parser(
        "fit", help="fit one GP + NMPC controller bundle per known terrain", formatter_class=fmt
    )
    f.add_argument(
        "--logs",
        nargs="+",
        default=None,
        help="excitation .mcap files or folders (a dataset folder: its excitation/*.mcap);"
        " omit to simulate an excitation run per terrain",
    )
    f.add_argument(
        "--catalog",
        default="paper",
        help="terrain catalog (conf/terrains/<name>.yaml or a path): a controller per known "
        "terrain",
    )
    f.add_argument(
        "--terrains",
        nargs="+",
        default=None,
        help="known terrains to fit (default: the catalog's known terrains; with --logs, those "
        "the logs hold)",
    )
    f.add_argument(
        "--duration",
        type=float,
        default=80.0,
        help="without --logs: simulated excitation seconds per terrain (20 pairs/s)",
    )
    f.add_argument("--seed", type=int, default=0, help="without --logs: excitation seed")
    f.add_argument("--topics", default=None, help="with --logs: topic map (name or path)")
    f.add_argument(
        "--sidecar", default=None, help="with --logs: YAML/CSV naming each log's terrain"
    )
    f.add_argument(
        "--hyperopt-points",
        type=int,
        default=None,
        help="pairs used for the marginal-likelihood fit (default: conf/control/gp.yaml);"
        " fewer is much faster (O(n^3))",
    )
    f.add_argument(
        "--restarts",
        type=int,
        default=None,
        help="random L-BFGS restarts (default: conf/control/gp.yaml)",
    )
    f.add_argument("--no-torchscript", action="store_true", help="skip the TorchScript GP export")
    f.add_argument(
        "--measure",
        nargs="*",
        default=["lane_change"],
        metavar="REF",
        help="references (conf/control/references.yaml) each controller tracks on a simulated "
        "field of its own terrain; the RMSE and how it was measured go into controllers.json "
        "(a registry policy's tracking_rmse_max_m); none given: not measured",
    )
    f.add_argument("--measure-seeds", nargs="+", type=int, default=[0], help="seeds of --measure")
    f.add_argument(
        "--tracking-logs",
        nargs="+",
        default=None,
        help="held-out tracking logs (a real robot: /plan, /odom, the controller named): measure "
        "each controller's RMSE on its own terrain from them instead of the simulator",
    )
    f.add_argument("--out", default="out/controllers", help="folder of controller bundles")
    f.add_argument("--force", action="store_true", help="replace existing bundles")
    f.add_argument("--quiet", action="store_true", help="no progress bar")

    lb = sub.add_parser(
        "label", help="eq. (1) navigation labels for unknown terrains", formatter_class=fmt
    )
    lb.add_argument("--controllers", default="out/controllers", help="bundles from `nav fit`")
    lb.add_argument(
        "--catalog",
        default=None,
        help="terrain catalog (name or path; default: the one the controllers were fitted for)",
    )
    lb.add_argument(
        "--terrains",
        nargs="+",
        default=None,
        help="terrains to label (default: the catalog's unknown and navigation-only terrains)",
    )
    lb.add_argument(
        "--references",
        nargs="+",
        default=None,
        help="reference names from conf/control/references.yaml (default: all 6)",
    )
    lb.add_argument(
        "--with-known",
        action="store_true",
        help="also run the known terrains, to check eq. (1)'s premise that each known "
        "terrain's own controller tracks it best (their labels stay their own)",
    )
    lb.add_argument("--seeds", nargs="+", type=int, default=[0], help="runs per reference")
    lb.add_argument(
        "--logs",
        nargs="+",
        default=None,
        help="label from tracking logs (/plan vs /odom, controller named in the log) "
        "instead of the simulator",
    )
    lb.add_argument("--topics", default=None, help="with --logs: topic map (name or path)")
    lb.add_argument(
        "--sidecar", default=None, help="with --logs: YAML/CSV naming each log's terrain"
    )
    lb.add_argument("--paper", default="paper", help="label table to compare with")
    lb.add_argument(
        "--out", default=None, help="label table to write (default: conf/labels/sim_eq1.yaml)"
    )
    lb.add_argument("--force", action="store_true", help="overwrite an existing table")
    lb.add_argument("--quiet", action="store_true", help="no progress bar")

    n = sub.add_parser(
        "navigate", help="adaptive vs single-terrain controllers on a course", formatter_class=fmt
    )
    n.add_argument(
        "--course",
        default="mulch_soil_artificial_grass",
        help="course in conf/sim/courses/ or a path to a course .yaml",
    )
    n.add_argument("--controllers", default="out/controllers", help="bundles from `nav fit`")
    n.add_argument(
        "--labels",
        default=None,
        help="label table for the oracle (name in conf/labels/ or path; default: the "
        "course's, falling back to `paper` when it does not exist yet)",
    )
    n.add_argument(
        "--baselines",
        nargs="+",
        default=None,
        help="single controllers to compare (default: the course's; `all` = every one)",
    )
    n.add_argument(
        "--references", nargs="+", default=None, help="subset of the course's references"
    )
    n.add_argument("--seeds", nargs="+", type=int, default=None, help="default: the course's seeds")
    n.add_argument(
        "--ckpt",
        default=None,
        help="VINet checkpoint (`python -m vinet_lightning fit`, e.g. runs/cls5/checkpoints/"
        "best.ckpt): adds `adaptive (VINet)`, the scheduler fed by VINet's predictions from "
        "the simulated camera and IMU (same_time pairing, the checkpoint's preprocessing)",
    )
    n.add_argument(
        "--bundle",
        default=None,
        help="robot bundle (`python -m vinet_lightning.deploy`): adds `adaptive (runtime)`, the "
        "on-robot loop (runtime/) driving the simulated robot from the bundle alone",
    )
    n.add_argument(
        "--prep",
        default=None,
        help="with --ckpt: preprocessing YAML the checkpoint was trained with; only for a "
        "checkpoint that does not carry its own (older ones; default conf/data/default.yaml)",
    )
    n.add_argument(
        "--live",
        nargs="?",
        const=8765,
        type=int,
        metavar="PORT",
        help="with --bundle: a live Foxglove view of the runtime's runs on 127.0.0.1:PORT "
        "(default 8765; runtime/live.py)",
    )
    n.add_argument("--out-dir", default="out/nav", help="where <course>.png and <course>.json go")
    n.add_argument("--force", action="store_true", help="overwrite existing outputs")
    n.add_argument("--quiet", action="store_true", help="no progress bar")
    return p
