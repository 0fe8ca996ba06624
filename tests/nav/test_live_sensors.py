"""The simulator's live-sensor hook: what a driver reads during the run is what gets recorded,
and reading it changes nothing in the log."""

from __future__ import annotations

import numpy as np
import pytest

from vinet_lightning.sim.recorder import make_driver, record
from vinet_lightning.sim.robot import load_robot
from vinet_lightning.sim.sensors import START_NS
from vinet_lightning.sim.world import load_world


class Peek:
    """A built-in driver that, when ``wants_sensors``, snapshots the live streams at ``at_s``."""

    def __init__(self, wants: bool, at_s: float = 2.5, every_tick: bool = False) -> None:
        world, robot = load_world("transition"), load_robot()
        self.inner = make_driver("wander", robot, world, seed=5)
        self.name = "wander"
        self.wants_sensors, self.at_s, self.every_tick = wants, at_s, every_tick
        self.snap = None

    def attach_sensors(self, live) -> None:
        self.live = live

    def reset(self, state) -> None:
        self.inner.reset(state)

    def command(self, t, odom):
        if self.every_tick and self.snap is None and self.live.ready_s() >= 0:
            ready = self.live.ready_s()  # read at every tick, as the runtime's driver does
            for stream in (self.live.imu, self.live.odom, self.live.pwm, self.live.frames):
                stream(ready)
        if self.wants_sensors and self.snap is None and t >= self.at_s - 1e-9:
            ready = self.live.ready_s()
            self.snap = {
                "t": t,
                "ready": ready,
                "imu": self.live.imu(ready),
                "odom": self.live.odom(ready),
                "pwm": self.live.pwm(ready),
                "frames": self.live.frames(ready),
            }
        return self.inner.command(t, odom)


@pytest.mark.parametrize("every_tick", [False, True], ids=["once", "every_tick"])
def test_live_streams_equal_the_recorded_log(tmp_path, every_tick):
    """Read once at 2.5 s, or at every tick (the streams then grow by each tick's new rows
    only: the IMU stream's recursions carry over), the values are the recorded ones, bit for bit."""
    from vinet_lightning.logs.reader import read_log
    from vinet_lightning.logs.streams import load_streams

    peek, plain = Peek(True, every_tick=every_tick), Peek(False)
    a, b = tmp_path / "peek.mcap", tmp_path / "plain.mcap"
    record("transition", a, duration_s=3.5, seed=5, driver=peek)
    record("transition", b, duration_s=3.5, seed=5, driver=plain)
    assert a.read_bytes() == b.read_bytes()  # the hook leaves the recording as it was

    snap = peek.snap
    assert snap["ready"] == snap["t"] - 1.0 / load_robot().imu.rate_hz  # one IMU period old
    st = load_streams(a)
    until = (START_NS + round(snap["ready"] * 1e9)) * 1e-9
    i_ns, acc, gyr = snap["imu"]
    rec_imu = st.imu[st.imu[:, 0] <= until + 1e-12]
    assert len(i_ns) == len(rec_imu) > 400
    assert np.array_equal(i_ns * 1e-9, rec_imu[:, 0])
    assert np.array_equal(np.column_stack([acc, gyr]), rec_imu[:, 1:])
    o_ns, o = snap["odom"]
    rec_odom = st.odom[st.odom[:, 0] <= until + 1e-12]
    assert np.array_equal(o_ns * 1e-9, rec_odom[:, 0])
    assert np.array_equal(o[:, [0, 1, 6, 7]], rec_odom[:, [1, 2, 4, 5]])  # x, y, v, w (noisy)
    p_ns, duty = snap["pwm"]
    rec_pwm = st.pwm[st.pwm[:, 0] <= until + 1e-12]
    assert np.array_equal(p_ns * 1e-9, rec_pwm[:, 0]) and np.array_equal(duty, rec_pwm[:, 1:])
    log = read_log(a, {"/camera/image/compressed"})
    frames = log.messages["/camera/image/compressed"]
    assert len(snap["frames"]) == 13  # 0.0, 0.2, ..., 2.4 s at 5 Hz
    for f, (t_log, msg) in zip(snap["frames"], frames):
        assert f.stamp_ns == t_log and f.jpeg == bytes(msg.data)
