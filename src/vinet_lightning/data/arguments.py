"""The command line of ``python -m vinet_lightning.data``: its parser (nothing heavy imported)."""

from __future__ import annotations

import argparse

__all__ = ["build_parser"]


def build_parser() -> argparse.ArgumentParser:
    """The parser of ``python -m vinet_lightning.data`` (prepare, inspect, repair, import)."""
    ap = argparse.ArgumentParser(
        prog="python -m vinet_lightning.data",
        description="ROS 2 logs (.mcap, rosbag2 dirs) -> cached, aligned VINet samples.",
    )
    sub = ap.add_subparsers(dest="cmd", required=True)
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--config", help="preprocessing YAML (default: conf/data/default.yaml)")
    common.add_argument("--topics", help="topic map: a name in conf/data/topics/ or a YAML path")
    common.add_argument(
        "--pairing",
        choices=["nearest", "same_time"],
        help="nearest: IMU window from when the robot passes the patch (training); "
        "same_time: window ending at the frame (run time)",
    )
    common.add_argument("--sidecar", help="YAML/CSV mapping logs (and time ranges) to terrains")
    p = sub.add_parser(
        "prepare",
        parents=[common],
        help="build the cache and print a summary",
        description="Preprocess every log into the cache (only what changed) and "
        "print samples per terrain and split and frames dropped per reason.",
    )
    p.add_argument("sources", nargs="+", help=".mcap files, rosbag2 dirs, folders or globs")
    p.add_argument("--cache-dir", help="cache folder (default from the config: cache/data)")
    p.add_argument("--workers", type=int, help="logs preprocessed in parallel (processes)")
    p.add_argument(
        "--skip-bad",
        action="store_true",
        help="skip logs that cannot be used (reported) instead of failing",
    )
    p.add_argument("--block-s", type=float, default=10.0, help="split block length, s (summary)")
    p.add_argument(
        "--guard-s",
        type=float,
        default=3.0,
        help="samples this close to another split's are left out, s (summary)",
    )
    p.add_argument("--seed", type=int, default=0, help="split seed (summary)")
    p.add_argument(
        "--terrains",
        default="paper",
        help="terrain catalog: a name in conf/terrains/ or a YAML path (default paper)",
    )
    p.add_argument(
        "--split",
        action="append",
        metavar="NAME",
        help="split(s) to summarise: known_unknown (cls5), all_known (cls11), by_log; "
        "repeat for several (default: both of the first two; cls5, cls11 for the paper catalog)",
    )
    p.add_argument(
        "--unlisted",
        choices=["error", "drop"],
        default="drop",
        help="terrains in the logs that the catalog lacks: listed and left out of the "
        "splits (drop, default) or refused (error)",
    )
    p.add_argument("--json", help="also write the summary as JSON to this file")
    q = sub.add_parser(
        "inspect",
        parents=[common],
        help="topics, rates, gaps of a log; a sheet",
        description="Describe what a log holds; with --sheet, preprocess it and "
        "draw a PNG contact sheet of patches with their IMU windows.",
    )
    q.add_argument("log", help="one .mcap file or rosbag2 directory")
    q.add_argument("--sheet", help="write a PNG contact sheet of samples here")
    q.add_argument("-n", type=int, default=24, help="samples on the sheet (default 24)")
    q.add_argument("--json", action="store_true", help="print the description as JSON")
    r = sub.add_parser(
        "repair",
        help="rewrite a damaged MCAP log as a clean, indexed one",
        description="Write everything recoverable from a damaged MCAP file (a "
        "recorder killed mid-run, flipped bits, a cut copy) to a new, indexed "
        "MCAP file with summary, chunk indexes and statistics, and print what "
        "was lost (like `mcap recover`). The output is written atomically.",
    )
    r.add_argument("log", help="the damaged .mcap file (a recorder's .mcap.tmp-* file too)")
    r.add_argument("out", help="the repaired .mcap file to write")
    r.add_argument("--force", action="store_true", help="overwrite an existing OUT")
    r.add_argument("--quiet", action="store_true", help="no progress bar")
    im = sub.add_parser(
        "import",
        help="convert another dataset's layout into MCAP logs",
        description="Convert a dataset in another layout into ROS 2 MCAP logs, "
        "one per run, with the terrain in each log's metadata. borealtc: "
        "SRC/<TERRAIN>/imu_XX.csv + pro_XX.csv (columns read by header name, "
        "rates from the time column) -> OUT/<TERRAIN>/<TERRAIN>_XX.mcap with "
        "/imu/data, /wheels (JointState: wheel velocities, motor currents) and "
        "/odom (wheel odometry); read them with --topics borealtc. Runs already "
        "imported are skipped (resumable) unless --force.",
    )
    im.add_argument("format", choices=["borealtc"], help="the dataset layout of SRC")
    im.add_argument("src", metavar="SRC", help="the dataset's root folder")
    im.add_argument("out", metavar="OUT", help="folder to write the MCAP logs into")
    im.add_argument("--force", action="store_true", help="rewrite logs that exist")
    im.add_argument(
        "--partition-s",
        type=float,
        default=None,
        help="cut each run into consecutive partitions of this many seconds, one "
        "log each (the published protocol's 5 s units; the tail is dropped)",
    )
    im.add_argument(
        "--track-m",
        type=float,
        default=0.555,
        help="wheel separation for the wheel odometry, m (Husky A200: 0.555)",
    )
    im.add_argument("--quiet", action="store_true", help="no progress bar")
    return ap
