"""The simulator-facing tracking driver: reference → (scheduler) → NMPC → GP → PWM."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping

import numpy as np

from vinet_lightning.control.controller import TerrainController
from vinet_lightning.control.reference import Reference
from vinet_lightning.control.scheduler import Scheduler

__all__ = ["StepLog", "TrackingDriver"]

Predictor = Callable[[float, float, float, float], "str | None"]  # (t, x, y, yaw) → class


@dataclasses.dataclass
class StepLog:
    """Per control tick: time, active controller, NMPC status, solve time and the raw prediction."""

    t: list[float] = dataclasses.field(default_factory=list)
    active: list[str] = dataclasses.field(default_factory=list)
    status: list[str] = dataclasses.field(default_factory=list)
    solve_s: list[float] = dataclasses.field(default_factory=list)
    prediction: list[str | None] = dataclasses.field(default_factory=list)


class TrackingDriver:
    """A sim ``Driver`` that tracks ``reference`` with one controller or a scheduled set.

    ``fixed`` names the single controller (a baseline or an eq. (1) run); otherwise every tick
    asks ``predictor`` for a class and the ``scheduler`` picks the active controller, which takes
    over the previous one's plan (warm start) on a switch.
    """

    def __init__(
        self,
        controllers: Mapping[str, TerrainController],
        reference: Reference,
        fixed: str | None = None,
        scheduler: Scheduler | None = None,
        predictor: Predictor | None = None,
    ) -> None:
        if (fixed is None) == (scheduler is None):
            raise ValueError("give either fixed=<terrain> or a scheduler (with a predictor)")
        if fixed is not None and fixed not in controllers:
            raise ValueError(f"no controller {fixed!r}; have {', '.join(controllers)}")
        self.controllers = dict(controllers)
        self.reference = reference
        self.fixed = fixed
        self.scheduler = scheduler
        self.predictor = predictor
        self.name = f"nmpc_{fixed}" if fixed else "nmpc_adaptive"
        self.log = StepLog()
        first = next(iter(self.controllers.values())).nmpc.settings
        self.ts, self.horizon = first.ts, first.horizon
        self.plan = np.stack([reference.t, reference.x, reference.y], 1)[::10]  # for /plan

    @property
    def wants_sensors(self) -> bool:
        """Whether the predictor reads camera/IMU messages during the run (VINet in the loop)."""
        return bool(getattr(self.predictor, "wants_sensors", False))

    def attach_sensors(self, live) -> None:
        """Hand the simulator's live sensors to the predictor (called before ``reset``)."""
        self.predictor.attach_sensors(live)

    def reset(self, state) -> None:
        """Start of a run: fresh warm starts, scheduler and log."""
        for c in self.controllers.values():
            c.nmpc.reset()
        if self.scheduler is not None:
            self.scheduler.reset()
        self.active = self.fixed or self.scheduler.active
        self.log = StepLog()
        self._sent_plan = False

    def command(self, t: float, odom):
        """One tick: choose the controller, solve eq. (4), map u through the terrain's GP."""
        from vinet_lightning.sim.drivers import Command

        pred = None
        if self.scheduler is not None:
            pred = self.predictor(t, odom.x, odom.y, odom.yaw) if self.predictor else None
            new = self.scheduler.update(t, pred)
            if new != self.active:
                self.controllers[new].nmpc.handover_from(self.controllers[self.active].nmpc)
                self.active = new
        ctl = self.controllers[self.active]
        tt = t + self.ts * np.arange(1, self.horizon + 1)
        pwm, res = ctl.command(
            np.array([odom.x, odom.y, odom.yaw]),
            self.reference.states(tt),
            self.reference.inputs(tt),
        )
        lg = self.log
        lg.t.append(t)
        lg.active.append(self.active)
        lg.status.append(res.status)
        lg.solve_s.append(res.solve_time_s)
        lg.prediction.append(pred)
        plan = None if self._sent_plan else self.plan
        self._sent_plan = True
        return Command(pwm=pwm, cmd_vel=(float(res.u[0]), float(res.u[1])), plan=plan)

    def fault_counts(self) -> dict[str, int]:
        """Faults summed over all controllers of this run."""
        total: dict[str, int] = {}
        for c in self.controllers.values():
            for k, v in dataclasses.asdict(c.nmpc.faults).items():
                total[k] = total.get(k, 0) + v
        return total
