"""The node's health as ``diagnostic_msgs/DiagnosticArray`` (``/diagnostics``, 1 Hz), one
``DiagnosticStatus`` per stage, as rqt_robot_monitor and Foxglove's diagnostics panel show them:

| name | OK | WARN | ERROR |
|---|---|---|---|
| ``vinet_terrain: inputs`` | every input fresh | waiting for an input, or one stale | — |
| ``vinet_terrain: perception`` | predictions since the last report | none while active, camera fresh | — |
| ``vinet_terrain: nmpc`` | no overrun since the last report | overruns (step or solve over budget) | — |
| ``vinet_terrain: fallback`` | normal mode | holding the last class | fallback controller or stop |
| ``vinet_terrain: bundle`` | configured: model, version, path | not configured | — |

Before ``activate`` the node reports its lifecycle state in each status (key ``state``).
"""

from __future__ import annotations

from typing import Any

from vinet_lightning.msgs import ros_header
from vinet_lightning.runtime.events import Event

__all__ = ["ERROR", "OK", "WARN", "Diagnostics"]

OK, WARN, ERROR = 0, 1, 2
_STALE = {"camera_stale": "camera", "imu_stale": "imu", "odom_stale": "odometry"}
_RECOVERED = {"camera_recovered": "camera", "imu_recovered": "imu", "odom_recovered": "odometry"}
_OVERRUNS = ("step_overrun", "nmpc_over_budget")


class Diagnostics:
    """Watches the node's events (:meth:`on_event`, a sink of the core's EventLog) and makes
    one DiagnosticArray dict per :meth:`report`."""

    def __init__(self, node: str = "vinet_terrain") -> None:
        self.node = node
        self.stale: set[str] = set()
        self._last: dict[str, float] = {}  # counts at the previous report
        self._t_last: float | None = None

    def on_event(self, ev: Event) -> None:
        """A runtime event: sensors going stale and recovering."""
        if ev.kind in _STALE:
            self.stale.add(_STALE[ev.kind])
        elif ev.kind in _RECOVERED:
            self.stale.discard(_RECOVERED[ev.kind])

    def _status(self, stage: str, level: int, message: str, **values: Any) -> dict:
        return {
            "level": level,
            "name": f"{self.node}: {stage}",
            "message": message,
            "hardware_id": self.node,
            "values": [{"key": k, "value": str(v)} for k, v in values.items()],
        }

    def report(self, now: float, core: Any, state: str) -> dict:
        """The DiagnosticArray at ``now`` of a node core (None before configure) in lifecycle
        ``state``."""
        counts = dict(core.events.counts) if core is not None else {}
        dt = None if self._t_last is None else max(now - self._t_last, 1e-9)
        delta = {k: counts.get(k, 0) - self._last.get(k, 0) for k in ("predictions", *_OVERRUNS)}
        self._last, self._t_last = counts, now
        st = []
        # inputs
        waiting = list(core.waiting) if core is not None else []
        if core is None:
            st.append(self._status("inputs", WARN, f"not configured ({state})", state=state))
        elif waiting or self.stale:
            why = [f"{s} stale" for s in sorted(self.stale)] + waiting
            st.append(self._status("inputs", WARN, "; ".join(why), state=state))
        else:
            st.append(self._status("inputs", OK, "all inputs fresh", state=state))
        # perception
        rate = delta["predictions"] / dt if dt else 0.0
        camera_ok = (
            state == "active"  # (inactive: no step, no perception)
            and core is not None
            and core.loop is not None
            and "camera" not in self.stale
        )
        lvl = WARN if camera_ok and dt and delta["predictions"] == 0 else OK
        msg = f"{rate:.1f} Hz" if dt else "starting"
        st.append(
            self._status(
                "perception",
                lvl,
                msg if lvl == OK else f"no prediction for {dt:.1f} s with the camera fresh",
                rate_hz=f"{rate:.2f}",
                predictions=counts.get("predictions", 0),
                frames_skipped=counts.get("frames_skipped", 0),
                frames_expired=counts.get("frames_expired", 0),
            )
        )
        # nmpc
        over = sum(delta[k] for k in _OVERRUNS)
        st.append(
            self._status(
                "nmpc",
                WARN if over else OK,
                f"{over} overrun(s) since the last report" if over else "within budget",
                **{k: counts.get(k, 0) for k in _OVERRUNS},
                safe_stops=counts.get("nmpc_safe_stop", 0),
            )
        )
        # fallback
        mode = core.loop.mode if core is not None and core.loop is not None else "normal"
        active = core.loop.active if core is not None and core.loop is not None else ""
        lvl = {"normal": OK, "hold": WARN}.get(mode, ERROR)
        text = {
            "normal": "normal",
            "hold": "holding the last class (a sensor is stale)",
            "fallback": f"fallback controller {active} at reduced speed",
            "stop": "safe stop: the sensors are stale",
        }[mode]
        st.append(self._status("fallback", lvl, text, mode=mode, controller=active))
        # bundle
        if core is None:
            st.append(self._status("bundle", WARN, f"not configured ({state})", state=state))
        else:
            rb = core.rb
            m = rb.manifest.model
            st.append(
                self._status(
                    "bundle",
                    OK,
                    f"{m.name} v{m.version}",
                    path=rb.bundle.root,
                    model=m.name,
                    version=m.version,
                    checkpoint_sha256=m.checkpoint_sha256,
                    classes=",".join(rb.class_names),
                    state=state,
                )
            )
        return {"header": ros_header(round(now * 1e9), ""), "status": st}
