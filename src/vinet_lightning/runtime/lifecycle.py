"""The ROS 2 managed-node state machine (``lifecycle_msgs``), transport-free.

Primary states unconfigured → inactive → active, and finalized; the transitions configure,
cleanup, activate, deactivate and shutdown, each through its transition state (configuring …)
as rclcpp_lifecycle does. Each state change is a ``lifecycle_msgs/TransitionEvent`` dict handed to
``on_event``. A transition not allowed from the current state is a :class:`TransitionError`
naming the state and what it allows; a callback that fails (returns False or raises) leaves the
node in its start state (the error kept in :attr:`Lifecycle.last_error`).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

from vinet_lightning.errors import UserError

__all__ = ["PRIMARY", "TRANSITIONS", "Lifecycle", "TransitionError"]

#: lifecycle_msgs/State ids of the primary states
PRIMARY = {0: "unknown", 1: "unconfigured", 2: "inactive", 3: "active", 4: "finalized"}
_BY_LABEL = {v: k for k, v in PRIMARY.items()}
#: transition id -> (label, start state, transition state (id, label), goal state)
TRANSITIONS: dict[int, tuple[str, str, tuple[int, str], str]] = {
    1: ("configure", "unconfigured", (10, "configuring"), "inactive"),
    2: ("cleanup", "inactive", (11, "cleaningup"), "unconfigured"),
    3: ("activate", "inactive", (13, "activating"), "active"),
    4: ("deactivate", "active", (14, "deactivating"), "inactive"),
    5: ("shutdown", "unconfigured", (12, "shuttingdown"), "finalized"),
    6: ("shutdown", "inactive", (12, "shuttingdown"), "finalized"),
    7: ("shutdown", "active", (12, "shuttingdown"), "finalized"),
}
_STATE_IDS = {**_BY_LABEL, **{lab: i for _, _, (i, lab), _ in TRANSITIONS.values()}}
#: the transition ids rclcpp reports on completing one (lifecycle_msgs/Transition's constants)
_DONE = {1: 10, 2: 20, 3: 30, 4: 40, 5: 50, 6: 50, 7: 50}


class TransitionError(UserError):
    """A transition not allowed from the current state (or not a transition at all)."""


class Lifecycle:
    """``change(id or label)`` runs ``callbacks[label]()`` (True: done) between the states."""

    def __init__(
        self,
        callbacks: dict[str, Callable[[], bool | None]],
        on_event: Callable[[dict], None] | None = None,
    ) -> None:
        self.callbacks = callbacks
        self.on_event = on_event or (lambda ev: None)
        self.state = "unconfigured"
        self.last_error: str | None = None

    @property
    def state_id(self) -> int:
        """The lifecycle_msgs/State id of the current state."""
        return _BY_LABEL[self.state]

    def state_message(self) -> dict:
        """lifecycle_msgs/State of the current state."""
        return {"id": self.state_id, "label": self.state}

    def allowed(self) -> list[str]:
        """The transition labels allowed from the current state."""
        return [lab for lab, start, _, _ in TRANSITIONS.values() if start == self.state]

    def resolve(self, transition: int | str) -> int:
        """A transition id, or a label (``configure``, ``shutdown`` …) from the current state →
        its id; TransitionError naming the state when it is not allowed from it."""
        allowed = ", ".join(self.allowed()) or "none"
        for tid, (lab, start, _, _) in TRANSITIONS.items():
            if transition in (tid, lab) and start == self.state:
                return tid
        name = TRANSITIONS[transition][0] if transition in TRANSITIONS else transition
        known = isinstance(transition, int) and transition in TRANSITIONS
        if not known and transition not in {lab for lab, *_ in TRANSITIONS.values()}:
            raise TransitionError(
                f"lifecycle: {transition!r} is not a transition (allowed from state "
                f"{self.state!r}: {allowed})"
            )
        raise TransitionError(
            f"lifecycle: transition {name!r} is not allowed from state {self.state!r} "
            f"(allowed: {allowed})"
        )

    def change(self, transition: int | str) -> bool:
        """Run one transition; True when it reached its goal state, False when its callback
        failed (the node back in its start state, :attr:`last_error` says why)."""
        tid = self.resolve(transition)
        label, start, (mid_id, mid), goal = TRANSITIONS[tid]
        self._event(tid, label, start, mid_id, mid)
        self.last_error = None
        try:
            ok = self.callbacks.get(label, lambda: True)()
            ok = True if ok is None else bool(ok)
        except Exception as exc:  # a failing configure (a bad bundle …): reported, not raised
            self.last_error, ok = f"{label}: {exc}", False
        if not ok and self.last_error is None:
            self.last_error = f"{label}: failed"
        end = goal if ok else start
        self._event(_DONE[tid] + (0 if ok else 1), f"on_{label}", mid, _BY_LABEL[end], end)
        self.state = end
        return ok

    def _event(self, tid: int, label: str, start: str, goal_id: int, goal: str) -> None:
        ev: dict[str, Any] = {
            "timestamp": time.time_ns(),
            "transition": {"id": tid, "label": label},
            "start_state": {"id": _STATE_IDS[start], "label": start},
            "goal_state": {"id": goal_id, "label": goal},
        }
        self.on_event(ev)
