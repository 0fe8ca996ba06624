"""BorealTC's CSV layout → ROS 2 MCAP logs, one per run (``data import borealtc SRC OUT``).

The dataset (LaRocque et al., IROS 2024, CC0) is ``SRC/<TERRAIN>/imu_XX.csv`` (columns ``time,
wx, wy, wz, ax, ay, az``) beside ``SRC/<TERRAIN>/pro_XX.csv`` (``time, curL, curR, velL, velR``:
motor currents and wheel velocities). Columns are read by their header names and rates from the
time column, never by position or an assumed rate: other datasets in this layout order and sample
them differently. Each run becomes ``OUT/<TERRAIN>/<TERRAIN>_XX.mcap`` with

- ``/imu/data`` ``sensor_msgs/msg/Imu`` at the CSV's own rate (orientation unknown: covariance -1),
- ``/wheels`` ``sensor_msgs/msg/JointState`` per ``pro_`` row: name ``[left_wheel, right_wheel]``,
  velocity ``[velL, velR]``, effort ``[curL, curR]``,
- ``/odom`` ``nav_msgs/msg/Odometry`` at the ``pro_`` times: differential-drive wheel odometry
  (v = (velL + velR) / 2, ω = (velR - velL) / track), which the datamodule's IMU-only sampling
  needs, and
- MCAP metadata ``borealtc``: ``terrain`` (the folder name), run, rates, source files.

With ``partition_s`` each run is instead cut into ``floor(duration / partition_s)`` consecutive
partitions written as their own logs ``<TERRAIN>_XX_pNNN.mcap``: the published protocol's unit
(5 s partitions dealt into stratified folds), so the ``by_log`` split over these logs is that
protocol's cross-validation with every window inside one partition.

Bad input is one :class:`~vinet_lightning.errors.UserError` naming the file and line. Outputs
are written atomically; existing ones are skipped (``force`` rewrites them), so a rerun resumes.
"""

from __future__ import annotations

import csv
import math
import re
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from vinet_lightning.atomic import atomic_path
from vinet_lightning.errors import UserError
from vinet_lightning.msgs import MSGDEFS, odometry, ros_header

__all__ = [
    "IMU_COLUMNS",
    "PRO_COLUMNS",
    "ImportResult",
    "Run",
    "find_runs",
    "import_borealtc",
    "read_csv_columns",
    "write_run",
]

IMU_COLUMNS = ("time", "wx", "wy", "wz", "ax", "ay", "az")
PRO_COLUMNS = ("time", "curL", "curR", "velL", "velR")
TOPICS = {
    "imu": ("/imu/data", "sensor_msgs/msg/Imu"),
    "wheels": ("/wheels", "sensor_msgs/msg/JointState"),
    "odom": ("/odom", "nav_msgs/msg/Odometry"),
}
HUSKY_TRACK_M = 0.555  # Husky A200 wheel separation (m), for the wheel odometry
_RUN = re.compile(r"^(imu|pro)_(\w+)\.csv$")


@dataclass(frozen=True)
class Run:
    """One recording: its terrain (folder name), id (the ``XX`` of ``imu_XX.csv``), CSV files."""

    terrain: str
    run_id: str
    imu: Path
    pro: Path

    @property
    def name(self) -> str:
        """The output log's stem, ``<TERRAIN>_<XX>``."""
        return f"{self.terrain}_{self.run_id}"


@dataclass
class ImportResult:
    """What an import wrote and skipped, and how long it took."""

    written: list[Path] = field(default_factory=list)
    skipped: list[Path] = field(default_factory=list)
    runs: int = 0
    seconds: float = 0.0
    per_terrain: dict[str, int] = field(default_factory=dict)  # runs per terrain

    def summary(self, fmt: str, out: str | Path) -> str:
        """One line: runs per terrain, logs written and skipped, into ``out``, and the time."""
        runs = ", ".join(f"{t} {n}" for t, n in sorted(self.per_terrain.items()))
        return (
            f"{fmt}: {self.runs} runs ({runs}); wrote {len(self.written)} logs, skipped "
            f"{len(self.skipped)} already imported, into {out} [{self.seconds:.1f} s]"
        )


def find_runs(src: str | Path) -> list[Run]:
    """The runs under ``src`` (``<TERRAIN>/imu_XX.csv`` with its ``pro_XX.csv``), sorted.

    An ``imu_`` file without its ``pro_`` (or the reverse), or no runs at all: UserError."""
    src = Path(src)
    if not src.is_dir():
        raise UserError(f"{src}: no such folder (expected BorealTC's <TERRAIN>/imu_XX.csv layout)")
    runs = []
    for folder in sorted(p for p in src.iterdir() if p.is_dir() and not p.name.startswith(".")):
        found: dict[str, dict[str, Path]] = {}
        for f in sorted(folder.iterdir()):
            m = _RUN.match(f.name)
            if m and f.is_file():
                found.setdefault(m.group(2), {})[m.group(1)] = f
        for rid, files in sorted(found.items()):
            for have, lack in (("imu", "pro"), ("pro", "imu")):
                if have in files and lack not in files:
                    raise UserError(
                        f"{files[have]}: no {lack}_{rid}.csv beside it; every run needs both "
                        f"imu_{rid}.csv and pro_{rid}.csv (remove the file or add its partner)"
                    )
            runs.append(Run(folder.name, rid, files["imu"], files["pro"]))
    if not runs:
        raise UserError(f"{src}: no <TERRAIN>/imu_XX.csv + pro_XX.csv runs found")
    return runs


def read_csv_columns(path: str | Path, columns: tuple[str, ...]) -> dict[str, np.ndarray]:
    """The named columns of a CSV with a header row (any order, extra columns ignored) as
    float64 arrays; the first column named must be a time that never goes backwards.

    A missing column, a short row, a non-numeric or non-finite field, time going backwards, or
    no data rows: UserError naming the file and line."""
    path = Path(path)
    with path.open(newline="", encoding="utf-8-sig") as fh:  # a BOM is not part of a name
        reader = csv.reader(fh)
        header = next(reader, None)
        if not header:
            raise UserError(f"{path}:1: empty file; expected a header row {','.join(columns)}")
        names = [h.strip() for h in header]
        missing = [c for c in columns if c not in names]
        if missing:
            raise UserError(
                f"{path}:1: missing column(s) {', '.join(missing)} in the header "
                f"({','.join(names)}); need {','.join(columns)}"
            )
        pos = [names.index(c) for c in columns]
        rows: list[list[float]] = []
        prev = -math.inf
        for line, row in enumerate(reader, start=2):
            if not row or all(not x.strip() for x in row):
                continue
            if len(row) < len(names):
                raise UserError(f"{path}:{line}: {len(row)} field(s), the header has {len(names)}")
            vals = []
            for c, k in zip(columns, pos):
                text = row[k].strip()
                try:
                    v = float(text)
                except ValueError:
                    v = math.nan
                if not math.isfinite(v):
                    raise UserError(f"{path}:{line}: column {c}: {text!r} is not a finite number")
                vals.append(v)
            if vals[0] < prev:
                raise UserError(
                    f"{path}:{line}: {columns[0]} goes backwards ({vals[0]!r} after {prev!r}); "
                    "rows must be in time order"
                )
            prev = vals[0]
            rows.append(vals)
    if not rows:
        raise UserError(f"{path}: a header but no data rows")
    arr = np.asarray(rows, dtype=np.float64)
    return {c: arr[:, i] for i, c in enumerate(columns)}


def _rate(t: np.ndarray) -> float:
    d = np.diff(t)
    d = d[d > 0]
    return float(1.0 / np.median(d)) if len(d) else 0.0


def _wheel_odometry(t: np.ndarray, vl: np.ndarray, vr: np.ndarray, track: float) -> np.ndarray:
    """Rows x, y, yaw, v, w at times t: the differential-drive twist, integrated (held)."""
    v = 0.5 * (vl + vr)
    w = (vr - vl) / track
    dt = np.diff(t, prepend=t[0])
    yaw = np.concatenate([[0.0], np.cumsum(w[:-1] * dt[1:])])
    x = np.concatenate([[0.0], np.cumsum(v[:-1] * np.cos(yaw[:-1]) * dt[1:])])
    y = np.concatenate([[0.0], np.cumsum(v[:-1] * np.sin(yaw[:-1]) * dt[1:])])
    return np.stack([x, y, yaw, v, w], axis=1)


def write_run(
    run: Run,
    out: Path,
    imu: dict[str, np.ndarray],
    pro: dict[str, np.ndarray],
    t_range: tuple[float, float] | None = None,
    track_m: float = HUSKY_TRACK_M,
    extra_meta: dict[str, str] | None = None,
) -> None:
    """Write one run (or the part of it in ``t_range`` = [start, end) s) as an MCAP log."""
    from mcap.writer import CompressionType
    from mcap_ros2.writer import Writer

    odom = _wheel_odometry(pro["time"], pro["velL"], pro["velR"], track_m)
    ti, tp = imu["time"], pro["time"]
    si = np.ones(len(ti), bool) if t_range is None else (ti >= t_range[0]) & (ti < t_range[1])
    sp = np.ones(len(tp), bool) if t_range is None else (tp >= t_range[0]) & (tp < t_range[1])
    events = [(round(ti[i] * 1e9), 0, "imu", int(i)) for i in np.flatnonzero(si)]
    events += [
        (round(tp[i] * 1e9), k, key, int(i))
        for i in np.flatnonzero(sp)
        for k, key in ((1, "wheels"), (2, "odom"))
    ]
    events.sort()
    meta = {
        "terrain": run.terrain,
        "run": run.name,
        "imu_csv": run.imu.name,
        "pro_csv": run.pro.name,
        "imu_rate_hz": f"{_rate(ti):.3f}",
        "wheel_rate_hz": f"{_rate(tp):.3f}",
        "odometry": f"differential drive, track {track_m} m",
        **(extra_meta or {}),
    }
    eye = [0.0] * 9
    cov_none = [-1.0] + [0.0] * 8
    with atomic_path(out) as tmp, tmp.open("wb") as fh:
        writer = Writer(fh, compression=CompressionType.ZSTD)
        schemas = {k: writer.register_msgdef(typ, MSGDEFS[typ]) for k, (_, typ) in TOPICS.items()}
        writer.add_metadata("borealtc", meta)
        for t_ns, _, key, i in events:
            if key == "imu":
                msg = {
                    "header": ros_header(t_ns, "imu_link"),
                    "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0},
                    "orientation_covariance": cov_none,
                    "angular_velocity": {"x": imu["wx"][i], "y": imu["wy"][i], "z": imu["wz"][i]},
                    "angular_velocity_covariance": eye,
                    "linear_acceleration": {
                        "x": imu["ax"][i],
                        "y": imu["ay"][i],
                        "z": imu["az"][i],
                    },
                    "linear_acceleration_covariance": eye,
                }
            elif key == "wheels":
                msg = {
                    "header": ros_header(t_ns, "base_link"),
                    "name": ["left_wheel", "right_wheel"],
                    "position": [],
                    "velocity": [float(pro["velL"][i]), float(pro["velR"][i])],
                    "effort": [float(pro["curL"][i]), float(pro["curR"][i])],
                }
            else:
                x, y, yaw, v, w = (float(a) for a in odom[i])
                msg = odometry(t_ns, x, y, yaw, v, w)
            writer.write_message(
                TOPICS[key][0], schemas[key], msg, log_time=t_ns, publish_time=t_ns
            )
        writer.finish()


def import_borealtc(
    src: str | Path,
    out: str | Path,
    *,
    force: bool = False,
    partition_s: float | None = None,
    track_m: float = HUSKY_TRACK_M,
    progress: bool | Callable[[int, int], None] = True,
) -> ImportResult:
    """Convert every run under ``src`` into MCAP logs under ``out`` (see module docstring).

    Every imu_ file must have its pro_ (checked first); runs whose outputs exist are skipped unless
    ``force``. ``progress``: a tqdm bar (True), none (False) or a callable (done, total)."""
    t0 = time.perf_counter()
    src, out = Path(src), Path(out)
    if partition_s is not None and partition_s <= 0:
        raise UserError(f"--partition-s: {partition_s} must be > 0")
    runs = find_runs(src)
    res = ImportResult(runs=len(runs))
    bar = None
    if progress is True:
        from tqdm import tqdm

        bar = tqdm(total=len(runs), desc="import borealtc", unit="run")
    for k, run in enumerate(runs):
        res.per_terrain[run.terrain] = res.per_terrain.get(run.terrain, 0) + 1
        folder = out / run.terrain
        done = folder / f".{run.name}.done" if partition_s else folder / f"{run.name}.mcap"
        if done.exists() and not force:
            res.skipped.append(done)
        else:
            imu = read_csv_columns(run.imu, IMU_COLUMNS)
            pro = read_csv_columns(run.pro, PRO_COLUMNS)
            if partition_s is None:
                write_run(run, done, imu, pro, track_m=track_m)
                res.written.append(done)
            else:
                start = float(imu["time"][0])
                n = math.floor((float(imu["time"][-1]) - start) / partition_s + 1e-9)
                for j in range(n):
                    rng = (start + j * partition_s, start + (j + 1) * partition_s)
                    path = folder / f"{run.name}_p{j:03d}.mcap"
                    write_run(
                        run,
                        path,
                        imu,
                        pro,
                        rng,
                        track_m,
                        {"partition": str(j), "partition_s": str(partition_s)},
                    )
                    res.written.append(path)
                with atomic_path(done) as tmp:  # the run's partitions are all there
                    tmp.write_text(f"{n}\n")
        if bar is not None:
            bar.update(1)
        elif callable(progress):
            progress(k + 1, len(runs))
    if bar is not None:
        bar.close()
    res.seconds = time.perf_counter() - t0
    return res
