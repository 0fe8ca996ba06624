"""The live Foxglove view: a WebSocket client completes the Foxglove handshake, reads the
advertised channels, subscribes to each and decodes one message of each while a replay runs;
a taken port is one clear error."""

from __future__ import annotations

import asyncio
import base64
import json
import struct
import threading

import numpy as np
import pytest

from vinet_lightning.errors import UserError
from vinet_lightning.runtime.live import CHANNELS, LiveView
from vinet_lightning.runtime.replay import replay


def _protobuf_class(channel: dict):
    """The message class of a protobuf channel, from its advertised FileDescriptorSet."""
    from google.protobuf import descriptor_pb2, descriptor_pool, message_factory

    fds = descriptor_pb2.FileDescriptorSet.FromString(base64.b64decode(channel["schema"]))
    pool = descriptor_pool.DescriptorPool()
    for f in fds.file:
        pool.Add(f)
    return message_factory.GetMessageClass(pool.FindMessageTypeByName(channel["schemaName"]))


async def _client(url: str, started: threading.Event, got: dict, timeout: float = 90.0):
    import websockets

    async with websockets.connect(url, subprotocols=["foxglove.sdk.v1"], max_size=None) as ws:
        assert ws.subprotocol == "foxglove.sdk.v1"
        info = json.loads(await ws.recv())
        assert info["op"] == "serverInfo"
        channels: dict[int, dict] = {}
        while set(c["topic"] for c in channels.values()) != set(CHANNELS):
            msg = json.loads(await asyncio.wait_for(ws.recv(), 10))
            if msg["op"] == "advertise":
                channels.update({c["id"]: c for c in msg["channels"]})
        got["channels"] = {c["topic"]: c for c in channels.values()}
        subs = [{"id": k, "channelId": cid} for k, cid in enumerate(channels)]
        await ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))
        by_sub = {s["id"]: channels[s["channelId"]] for s in subs}
        started.set()
        loop = asyncio.get_running_loop()
        t_end = loop.time() + timeout
        while len(got["decoded"]) < len(CHANNELS) and loop.time() < t_end:
            frame = await asyncio.wait_for(ws.recv(), t_end - loop.time())
            if isinstance(frame, str) or frame[0] != 1:  # 1: message data
                continue
            sub, log_ns = struct.unpack_from("<IQ", frame, 1)
            ch, payload = by_sub[sub], frame[13:]
            if ch["topic"] in got["decoded"]:
                continue
            if ch["encoding"] == "json":
                got["decoded"][ch["topic"]] = (log_ns, json.loads(payload))
            else:
                assert ch["encoding"] == "protobuf" and ch["schemaEncoding"] == "protobuf"
                got["decoded"][ch["topic"]] = (log_ns, _protobuf_class(ch).FromString(payload))


def test_live_view_serves_every_channel_during_a_replay(robot_bundle, log, settings):
    live = LiveView(robot_bundle, port=0, say=None)
    got: dict = {"decoded": {}}
    started = threading.Event()
    err: list = []

    def client():
        try:
            asyncio.run(_client(live.url, started, got))
        except Exception as exc:  # surfaced below
            err.append(exc)

    th = threading.Thread(target=client)
    th.start()
    try:
        assert started.wait(60), err
        res = replay(robot_bundle, log, settings, say=None, prepare=live.attach)
        th.join(60)
    finally:
        live.close()
    assert not err, err
    d = got["decoded"]
    assert set(d) == set(CHANNELS)
    assert {t: c["schemaName"] for t, c in got["channels"].items()} == CHANNELS
    import cv2

    img = d["/live/camera"][1]
    assert img.format == "jpeg" and img.frame_id == "camera"
    pix = cv2.imdecode(np.frombuffer(img.data, np.uint8), cv2.IMREAD_COLOR)
    assert pix.shape[:2] == (96, 128)
    # the outline is drawn in yellow (BGR 0, 255, 255): the synthetic scenes have none
    yellow = (pix[:, :, 0] < 90) & (pix[:, :, 1] > 200) & (pix[:, :, 2] > 200)
    assert yellow.sum() > 40
    prob = d["/live/probabilities"][1]
    assert set(prob["probabilities"]) == set(robot_bundle.class_names)
    assert sum(prob["probabilities"].values()) == pytest.approx(1.0, abs=1e-4)
    assert prob["terrain"] == max(prob["probabilities"], key=prob["probabilities"].get)
    status = d["/live/status"][1]
    assert status["active"] in robot_bundle.controllers and status["mode"] == "normal"
    scene = d["/live/scene"][1]
    ids = {e.id for e in scene.entities}
    assert "executed" in ids and all(e.frame_id == "odom" for e in scene.entities)
    # every step was published, and each prediction
    n = len(res.steps)
    assert live.published["/live/status"] == n and live.published["/live/scene"] == n
    assert live.published["/live/probabilities"] == sum(s.prediction is not None for s in res.steps)


def test_a_taken_port_is_one_clear_error(robot_bundle):
    live = LiveView(robot_bundle, port=0, say=None)
    try:
        with pytest.raises(UserError, match=f"--live {live.port}: cannot serve on 127.0.0.1"):
            LiveView(robot_bundle, port=live.port, say=None)
    finally:
        live.close()


def test_the_shipped_layout_shows_the_advertised_channels():
    import re
    from pathlib import Path

    text = (Path(__file__).parents[2] / "docs" / "foxglove_layout.json").read_text()
    layout = json.loads(text)
    used = set(re.findall(r'"(/live/[a-z_]+)', text))
    assert used == set(CHANNELS)  # every panel on a served channel, every channel on a panel
    panels = set(layout["configById"])

    def leaves(node):
        return {node} if isinstance(node, str) else leaves(node["first"]) | leaves(node["second"])

    assert leaves(layout["layout"]) == panels
