"""Fixtures for the simulator tests: constant-PWM drivers and short real logs."""

from __future__ import annotations

import pytest

from vinet_lightning.sim.drivers import Command
from vinet_lightning.sim.robot import load_robot


class ConstantPwm:
    """Holds one PWM pair (a driver for physics tests)."""

    def __init__(self, left: float, right: float, until: float = float("inf")):
        self.pwm, self.until = (left, right), until

    def reset(self, state):
        pass

    def command(self, t, odom):
        return Command(pwm=self.pwm if t < self.until else (0.0, 0.0))


@pytest.fixture(scope="session")
def robot():
    return load_robot()


@pytest.fixture(scope="session")
def short_log(tmp_path_factory):
    """A 2 s perception log on the transition world (camera, IMU, cmd_vel)."""
    from vinet_lightning.sim.recorder import record

    out = tmp_path_factory.mktemp("logs") / "short.mcap"
    res = record("transition", out, duration_s=2.0, seed=3, driver="wander")
    return out, res
