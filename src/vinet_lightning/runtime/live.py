"""A live view of the runtime in Foxglove: a WebSocket server (``foxglove-sdk``) on 127.0.0.1.

``runtime --replay LOG --live [PORT]``, ``runtime --sim COURSE --live``, ``dds_node --live`` and
``nav navigate --bundle B --live`` serve, while the loop runs:

| channel | schema | what |
|---|---|---|
| /live/camera | foxglove.CompressedImage | each perceived frame, the patch outline and the predicted class drawn on it |
| /live/probabilities | JSON | t, terrain, confidence, probabilities per class |
| /live/scene | foxglove.SceneUpdate | the NMPC's plan and the executed path (frame ``odom``) |
| /live/status | JSON | t, mode, active controller, NMPC status, u = (v, ω), PWM left/right |

Open it in the Foxglove app (``Open connection`` → ``ws://127.0.0.1:PORT``) with the layout
``docs/foxglove_layout.json``. The view taps the loop from outside (:meth:`LiveView.attach`
wraps the loop's ``on_frame`` and ``step``), so replay, sim and the nodes run unchanged.
"""

from __future__ import annotations

import math
import time
from collections import OrderedDict, deque
from collections.abc import Callable
from typing import Any

import numpy as np

from vinet_lightning.errors import UserError

__all__ = ["CHANNELS", "LiveView"]

CHANNELS = {
    "/live/camera": "foxglove.CompressedImage",
    "/live/probabilities": "vinet.Probabilities",
    "/live/scene": "foxglove.SceneUpdate",
    "/live/status": "vinet.Status",
}
_PROB_SCHEMA = {
    "type": "object",
    "title": "vinet.Probabilities",
    "properties": {
        "t": {"type": "number"},
        "terrain": {"type": "string"},
        "confidence": {"type": "number"},
        "probabilities": {"type": "object", "additionalProperties": {"type": "number"}},
    },
}
_STATUS_SCHEMA = {
    "type": "object",
    "title": "vinet.Status",
    "properties": {
        "t": {"type": "number"},
        "mode": {"type": "string"},
        "active": {"type": "string"},
        "status": {"type": "string"},
        "v": {"type": "number"},
        "w": {"type": "number"},
        "left": {"type": "number"},
        "right": {"type": "number"},
    },
}
_FRAMES = 8  # frames remembered until their prediction comes
_PATH = 4000  # executed poses kept


def _ns(t: float) -> int:
    return round(t * 1e9)


class LiveView:
    """The Foxglove server and its channels; ``attach(loop)`` to a RuntimeLoop."""

    def __init__(
        self,
        rb: Any,
        port: int = 8765,
        host: str = "127.0.0.1",
        say: Callable[[str], None] | None = print,
        realtime: bool = False,
    ) -> None:
        """``realtime``: pace the loop's steps at wall-clock rate (a replay runs faster)."""
        import foxglove
        from foxglove.channels import CompressedImageChannel, SceneUpdateChannel

        self.rb, self.realtime = rb, realtime
        self.ctx = foxglove.Context()
        try:
            self.server = foxglove.start_server(
                name="vinet_lightning runtime", host=host, port=port, context=self.ctx
            )
        except Exception as exc:  # the SDK's error for a taken port or a bad host
            raise UserError(
                f"--live {port}: cannot serve on {host}:{port} ({exc}); pick another "
                "port (--live PORT, 0 = any free one) or stop what uses it"
            ) from None
        self.port = self.server.port
        self.url = f"ws://{host}:{self.port}"
        self.ch_img = CompressedImageChannel("/live/camera", context=self.ctx)
        self.ch_prob = foxglove.Channel(
            "/live/probabilities", message_encoding="json", schema=_PROB_SCHEMA, context=self.ctx
        )
        self.ch_scene = SceneUpdateChannel("/live/scene", context=self.ctx)
        self.ch_status = foxglove.Channel(
            "/live/status", message_encoding="json", schema=_STATUS_SCHEMA, context=self.ctx
        )
        self.frames: OrderedDict[float, tuple] = OrderedDict()
        self.path: deque = deque(maxlen=_PATH)
        self.published = {k: 0 for k in CHANNELS}
        self._wall0: tuple[float, float] | None = None
        if say:
            say(
                f"live view: {self.url} (Foxglove: Open connection; layout docs/foxglove_layout.json)"
            )

    # -- taps ------------------------------------------------------------------------------
    def attach(self, loop: Any) -> Any:
        """Wrap ``loop.on_frame`` (frames remembered for their prediction) and ``loop.step``
        (each step published); returns the loop."""
        on_frame, step = loop.on_frame, loop.step

        def frame(t, msg, img_type, cam):
            self.frames[float(t)] = (msg, img_type, cam)
            while len(self.frames) > _FRAMES:
                self.frames.popitem(last=False)
            on_frame(t, msg, img_type, cam)

        def stepped(t, x0, reference, t_ref=None):
            self._pace(t)
            out = step(t, x0, reference, t_ref)
            self.publish(loop, out, x0)
            return out

        loop.on_frame, loop.step = frame, stepped
        return loop

    def attach_driver(self, driver: Any) -> Any:
        """A ``runtime.sim_driver.RuntimeDriver``: each run's new loop is attached at reset."""
        reset = driver.reset

        def attached_reset(state):
            reset(state)
            self.path.clear()
            self.attach(driver.loop)

        driver.reset = attached_reset
        return driver

    def node_step(self, core: Any) -> Callable[[Any, list], None]:
        """A ``DdsNode`` ``on_step`` callback: the node core's loop, attached once it exists."""
        state = {"loop": None}

        def on_step(out, msgs):
            if core.loop is not None and state["loop"] is not core.loop:
                state["loop"] = core.loop
                on_frame = core.loop.on_frame

                def frame(t, msg, img_type, cam):
                    self.frames[float(t)] = (msg, img_type, cam)
                    while len(self.frames) > _FRAMES:
                        self.frames.popitem(last=False)
                    on_frame(t, msg, img_type, cam)

                core.loop.on_frame = frame
            self.publish(core.loop, out, core.pose)

        return on_step

    def _pace(self, t: float) -> None:
        if not self.realtime:
            return
        now = time.monotonic()
        if self._wall0 is None:
            self._wall0 = (now, t)
        due = self._wall0[0] + (t - self._wall0[1])
        if due > now:
            time.sleep(due - now)

    # -- publishing ------------------------------------------------------------------------
    def publish(self, loop: Any, out: Any, x0: Any) -> None:
        """One step's view: status, scene, and the prediction's frame and probabilities."""
        ns = _ns(out.t)
        self.ch_status.log(
            {
                "t": out.t,
                "mode": out.mode,
                "active": out.active,
                "status": out.status,
                "v": float(out.u[0]),
                "w": float(out.u[1]),
                "left": float(out.pwm[0]),
                "right": float(out.pwm[1]),
            },
            log_time=ns,
        )
        self.published["/live/status"] += 1
        if x0 is not None:
            self.path.append((float(x0[0]), float(x0[1])))
        self._scene(out, ns)
        p = out.prediction
        if p is not None:
            probs = {c: float(v) for c, v in zip(self.rb.class_names, p.probabilities)}
            self.ch_prob.log(
                {
                    "t": p.t,
                    "terrain": p.terrain or "",
                    "confidence": float(p.confidence) if math.isfinite(p.confidence) else -1.0,
                    "probabilities": probs,
                },
                log_time=ns,
            )
            self.published["/live/probabilities"] += 1
            if loop is not None:
                self._image(loop, p, ns)

    def _scene(self, out: Any, ns: int) -> None:
        from foxglove import messages as fm

        ts = fm.Timestamp(sec=ns // 1_000_000_000, nsec=ns % 1_000_000_000)

        def line(pts, rgba, width):
            return fm.LinePrimitive(
                type=fm.LinePrimitiveLineType.LineStrip,
                thickness=width,
                scale_invariant=True,
                points=[fm.Point3(x=x, y=y, z=0.0) for x, y in pts],
                color=fm.Color(r=rgba[0], g=rgba[1], b=rgba[2], a=rgba[3]),
            )

        ents = [
            fm.SceneEntity(
                timestamp=ts,
                frame_id="odom",
                id="executed",
                lines=[line(list(self.path), (0.2, 0.6, 1.0, 1.0), 2.0)],
            )
        ]
        if out.plan is not None:
            ents.append(
                fm.SceneEntity(
                    timestamp=ts,
                    frame_id="odom",
                    id="plan",
                    lines=[
                        line(
                            [(float(a), float(b)) for a, b, _ in out.plan],
                            (1.0, 0.5, 0.0, 1.0),
                            3.0,
                        )
                    ],
                )
            )
        self.ch_scene.log(fm.SceneUpdate(entities=ents), log_time=ns)
        self.published["/live/scene"] += 1

    def _image(self, loop: Any, pred: Any, ns: int) -> None:
        """The frame the prediction came from, with its patch outline and class."""
        import cv2
        from foxglove.messages import CompressedImage, Timestamp

        from vinet_lightning.preprocess.images import decode_image
        from vinet_lightning.preprocess.samples import frame_pose

        f = self.frames.get(float(pred.t))
        if f is None:
            return
        msg, img_type, cam = f
        try:
            img = decode_image(msg, img_type).copy()
        except ValueError:
            return
        pose = frame_pose(pred.t, cam, loop.odom.view(), loop.cfg)
        if not isinstance(pose, str):
            n = loop.cfg.patch.size_px - 1
            c = np.array([[0, 0, 1], [n, 0, 1], [n, n, 1], [0, n, 1]], float) @ pose[1].T
            uv = (c[:, :2] / c[:, 2:3]).round().astype(np.int32)
            cv2.polylines(img, [uv.reshape(-1, 1, 2)], True, (0, 255, 255), 2, cv2.LINE_AA)
        label = f"{pred.terrain or 'NaN'} {pred.confidence:.2f}"
        cv2.putText(img, label, (4, 16), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (0, 0, 0), 3, cv2.LINE_AA)
        cv2.putText(
            img, label, (4, 16), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (255, 255, 255), 1, cv2.LINE_AA
        )
        ok, buf = cv2.imencode(".jpg", img, [cv2.IMWRITE_JPEG_QUALITY, 85])
        if ok:
            self.ch_img.log(
                CompressedImage(
                    timestamp=Timestamp(sec=ns // 1_000_000_000, nsec=ns % 1_000_000_000),
                    frame_id="camera",
                    data=buf.tobytes(),
                    format="jpeg",
                ),
                log_time=ns,
            )
            self.published["/live/camera"] += 1

    def close(self) -> None:
        """Stop the server."""
        self.server.stop()
