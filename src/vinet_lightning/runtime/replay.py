"""Replay a recorded log through the runtime: messages in time order, a step per control period.

Any robot's log, through a topic map (the bundle's by default). The reference the NMPC tracks is
the log's own odometry path ahead of the robot (a replay is open loop: the commands are computed
and logged, not applied; the pose at each step is the recorded one, and so is the reference's
time; at reduced speed the reference ahead is compressed accordingly). ``blackout`` silences a
sensor for a time span (seconds from the log's start), or makes every NMPC solve in it arrive too
late (``nmpc``: a time budget of zero), to drill the fault handling on real data.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from vinet_lightning.errors import LogError, UserError
from vinet_lightning.logs.reader import read_log
from vinet_lightning.logs.streams import extract_streams, msg_time_ns
from vinet_lightning.logs.topics import TopicMap, load_topic_map
from vinet_lightning.preprocess.samples import sensor_models
from vinet_lightning.runtime.loop import RuntimeLoop, StepOutput
from vinet_lightning.runtime.perception import Perception
from vinet_lightning.runtime.robot_bundle import RobotBundle
from vinet_lightning.runtime.settings import RuntimeSettings

__all__ = ["PathReference", "ReplayResult", "replay"]

#: what a drill can silence: a sensor's messages, or the NMPC (every solve counts as too late)
SENSORS = ("camera", "imu", "nmpc")


class PathReference:
    """A reference from recorded poses and twists: rows t, x, y, yaw, v, w (held at the ends)."""

    def __init__(self, odom: np.ndarray) -> None:
        self.t = odom[:, 0]
        self.xyth = np.stack([odom[:, 1], odom[:, 2], np.unwrap(odom[:, 3])], 1)
        self.vw = odom[:, 4:6]

    def states(self, times: np.ndarray) -> np.ndarray:
        """(M, 3) x, y, θ at ``times``."""
        return np.stack([np.interp(times, self.t, c) for c in self.xyth.T], 1)

    def inputs(self, times: np.ndarray) -> np.ndarray:
        """(M, 2) v, ω at ``times``."""
        return np.stack([np.interp(times, self.t, c) for c in self.vw.T], 1)


@dataclass
class ReplayResult:
    """What a replay did: its steps' decisions, the loop (events, latency, samples)."""

    log: Path
    loop: RuntimeLoop
    steps: list[StepOutput] = field(default_factory=list)
    out: Path | None = None


def _blackout(spec: dict[str, tuple[float, float]] | None) -> dict[str, tuple[float, float]]:
    spec = dict(spec or {})
    for k, (a, b) in spec.items():
        if k not in SENSORS or not a < b:
            raise UserError(
                f"--blackout {k}:{a}:{b}: need a sensor of {', '.join(SENSORS)} "
                "and START < END (seconds from the log's start)"
            )
    return spec


def replay(
    rb: RobotBundle,
    log_path: str | Path,
    settings: RuntimeSettings,
    topics: str | Path | TopicMap | None = None,
    out: str | Path | None = None,
    say: Callable[[str], None] | None = print,
    blackout: dict | None = None,
    perception: Perception | None = None,
    keep_samples: bool = False,
    keep_steps: bool = True,
    prepare: Callable[[RuntimeLoop], None] | None = None,
) -> ReplayResult:
    """Run the loop over one log (see module docstring); ``out``: write the MCAP output log.
    ``prepare`` is called with the loop before the first message (e.g. to set a fault drill)."""
    log_path = Path(log_path)
    tmap = load_topic_map(topics) if topics is not None else load_topic_map(rb.prep.topics)
    black = _blackout(blackout)
    log = read_log(log_path, set(tmap.streams().values()))
    st = extract_streams(log, tmap, require=("odom", "imu"))
    cams, r_bi = sensor_models(log, tmap)
    frames = log.messages.get(tmap.image, []) if tmap.image else []
    header = tmap.time_base == "header"
    t_frames = np.array([msg_time_ns(m, t, header) * 1e-9 for t, m in frames])
    order = np.argsort(t_frames, kind="stable")
    img_type = log.types.get(tmap.image, "") if frames else ""
    if st.pwm.shape[1] - 1 != rb.pwm_fields:
        raise LogError(
            f"{log_path}: topic {tmap.pwm}: {st.pwm.shape[1] - 1} PWM field(s), the "
            f"model takes {rb.pwm_fields} (pwm_fields in the topic map)"
        )
    loop = RuntimeLoop(rb, settings, r_bi, perception=perception, keep_samples=keep_samples)
    if prepare is not None:
        prepare(loop)
    t_begin = float(max(st.odom[0, 0], st.imu[0, 0]))
    t_end = float(st.odom[-1, 0])
    ref = PathReference(st.odom)
    res = ReplayResult(log_path, loop)

    def silent(sensor: str, t: np.ndarray) -> np.ndarray:
        if sensor not in black:
            return np.zeros(len(t), dtype=bool)
        a, b = black[sensor]
        return (t >= t_begin + a) & (t < t_begin + b)

    imu_keep = ~silent("imu", st.imu[:, 0])
    imu = st.imu[imu_keep]
    frame_keep = order[~silent("camera", t_frames[order])] if len(frames) else order
    if say:
        loop.events.sinks.append(
            lambda ev: say(f"t=+{ev.t - t_begin:7.2f} s  {ev.kind:<18} {ev.detail}")
        )
    n_steps = math.floor((t_end - t_begin) * rb.control_hz) + 1
    i_imu = i_odom = i_pwm = i_frame = 0
    sink = None
    if out is not None:
        from vinet_lightning.runtime.mcap_log import McapSink

        sink = McapSink(out, rb.class_names).__enter__()
        loop.events.sinks.append(sink.event)
        loop.on_prediction = sink.prediction
    budgets = [c.nmpc.settings.time_budget_s for c in loop.controllers.values()]
    ok = False
    try:
        for k in range(n_steps):
            t = t_begin + k / rb.control_hz
            t0 = loop.latency.start()
            j = int(np.searchsorted(imu[:, 0], t, side="right"))
            if j > i_imu:
                loop.on_imu(imu[i_imu:j, 0], imu[i_imu:j, 1:7])
                i_imu = j
            j = int(np.searchsorted(st.odom[:, 0], t, side="right"))
            for row in st.odom[i_odom:j]:
                loop.on_odom(*row)
            i_odom = max(i_odom, j)
            j = int(np.searchsorted(st.pwm[:, 0], t, side="right")) if len(st.pwm) else 0
            for row in st.pwm[i_pwm:j]:
                loop.on_pwm(row[0], row[1:])
            i_pwm = max(i_pwm, j)
            while i_frame < len(frame_keep) and t_frames[frame_keep[i_frame]] <= t:
                f = int(frame_keep[i_frame])
                loop.on_frame(float(t_frames[f]), frames[f][1], img_type, cams[f])
                i_frame += 1
            loop.latency.since("ingest", t0)
            x0 = ref.states(np.array([t]))[0]
            late = bool(silent("nmpc", np.array([t]))[0])
            for c, b in zip(loop.controllers.values(), budgets):
                c.nmpc.settings.time_budget_s = 0.0 if late else b
            step = loop.step(t, x0, ref, t_ref=t)
            if sink is not None:
                t1 = loop.latency.start()
                sink.step(step)
                loop.latency.since("output", t1)
            if keep_steps:
                res.steps.append(step)
        ok = True
    finally:
        for c, b in zip(loop.controllers.values(), budgets):
            c.nmpc.settings.time_budget_s = b
        if sink is not None:
            sink.metadata = {
                "log": str(log_path),
                "bundle": str(rb.bundle.root),
                "counts": dict(loop.events.counts),
                "latency": loop.latency.summary(),
                "switches": loop.scheduler.history,
            }
            exc = (None, None, None) if ok else (RuntimeError, RuntimeError("replay failed"), None)
            sink.__exit__(*exc)
            res.out = Path(out) if ok else None
    return res
