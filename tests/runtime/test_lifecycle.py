"""The managed node: the lifecycle state machine alone, then the DDS node in this process on
loopback with a client written from rmw_cyclonedds' service mapping (``rq/<svc>Request`` /
``rr/<svc>Reply``, ``lifecycle_msgs::srv::dds_::*_Request_`` types led by its request header
``{uint64 guid; int64 seq}``), none of the node's own DDS types: no command before activate,
commands while active, one zero command on deactivate and none after; a refused transition
names the state and answers success=false; TransitionEvents on ~/transition_event."""

import os
import threading
import time
from dataclasses import dataclass

import pytest
from cyclonedds.idl import IdlStruct
from cyclonedds.idl import types as T

from vinet_lightning.runtime.lifecycle import Lifecycle, TransitionError


def test_the_state_machine_follows_the_managed_node_transitions():
    events = []
    calls = []
    lc = Lifecycle(
        {k: (lambda k=k: calls.append(k)) for k in ("configure", "activate")}, events.append
    )
    assert (lc.state, lc.state_id) == ("unconfigured", 1)
    with pytest.raises(
        TransitionError, match="'activate' is not allowed from state 'unconfigured'"
    ):
        lc.change("activate")
    assert lc.state == "unconfigured" and not calls and not events
    assert lc.change("configure") and lc.state == "inactive"
    assert lc.change(3) and lc.state == "active"  # activate by its id
    assert calls == ["configure", "activate"]
    with pytest.raises(TransitionError, match=r"not allowed from state 'active'.*deactivate"):
        lc.change("configure")
    assert lc.change("shutdown") and lc.state == "finalized"  # active_shutdown (7)
    # each transition: start -> transition state -> goal, as rclcpp_lifecycle publishes them
    hops = [(e["start_state"]["label"], e["goal_state"]["label"]) for e in events]
    assert hops == [
        ("unconfigured", "configuring"), ("configuring", "inactive"),
        ("inactive", "activating"), ("activating", "active"),
        ("active", "shuttingdown"), ("shuttingdown", "finalized"),
    ]  # fmt: skip
    assert events[0]["transition"] == {"id": 1, "label": "configure"}
    assert events[-2]["transition"]["id"] == 7
    with pytest.raises(TransitionError, match="'bogus' is not a transition"):
        lc.change("bogus")


def test_a_failing_configure_stays_unconfigured_and_says_why():
    def bad():
        raise FileNotFoundError("dist/nothing: no such bundle")

    lc = Lifecycle({"configure": bad})
    assert lc.change("configure") is False
    assert lc.state == "unconfigured" and "no such bundle" in lc.last_error


# -- on the wire -----------------------------------------------------------------------------
# lifecycle_msgs' services as rmw_cyclonedds puts them on DDS, written here from the mapping (not
# from the node's dds_types): the request header {uint64 guid; int64 seq} leads each sample
@dataclass
class Transition(IdlStruct, typename="lifecycle_msgs::msg::dds_::Transition_"):
    id: T.uint8
    label: str


@dataclass
class State(IdlStruct, typename="lifecycle_msgs::msg::dds_::State_"):
    id: T.uint8
    label: str


@dataclass
class ChangeReq(IdlStruct, typename="lifecycle_msgs::srv::dds_::ChangeState_Request_"):
    guid: T.uint64
    seq: T.int64
    transition: Transition


@dataclass
class ChangeRep(IdlStruct, typename="lifecycle_msgs::srv::dds_::ChangeState_Response_"):
    guid: T.uint64
    seq: T.int64
    success: bool


@dataclass
class GetReq(IdlStruct, typename="lifecycle_msgs::srv::dds_::GetState_Request_"):
    guid: T.uint64
    seq: T.int64


@dataclass
class GetRep(IdlStruct, typename="lifecycle_msgs::srv::dds_::GetState_Response_"):
    guid: T.uint64
    seq: T.int64
    current_state: State


class _Client:
    """A ROS 2 service client the rmw_cyclonedds way: request on rq/<svc>Request, the reply with
    our guid and sequence number on rr/<svc>Reply."""

    def __init__(self, dp, service: str, req_t, rep_t, guid: int):
        from cyclonedds.pub import DataWriter
        from cyclonedds.qos import Policy, Qos
        from cyclonedds.sub import DataReader
        from cyclonedds.topic import Topic

        qos = Qos(
            Policy.Reliability.Reliable(0),
            Policy.History.KeepLast(10),
            Policy.DataRepresentation(use_cdrv0_representation=True),
        )
        self.w = DataWriter(dp, Topic(dp, f"rq/{service}Request", req_t), qos=qos)
        self.r = DataReader(dp, Topic(dp, f"rr/{service}Reply", rep_t), qos=qos)
        self.req_t, self.guid, self.seq = req_t, guid, 0

    def call(self, timeout_s: float = 20.0, **fields):
        t_end = time.time() + timeout_s
        while self.w.get_publication_matched_status().current_count == 0:
            assert time.time() < t_end, "the service never matched"
            time.sleep(0.02)
        self.seq += 1
        self.w.write(self.req_t(guid=self.guid, seq=self.seq, **fields))
        while time.time() < t_end:
            for rep in self.r.take(N=16):
                if rep.guid == self.guid and rep.seq == self.seq:
                    return rep
            time.sleep(0.01)
        raise AssertionError(f"no reply to request {self.seq}")


@pytest.fixture()
def managed(robot_bundle, settings):
    """The DDS node spinning in a thread (unconfigured), a probe and the lifecycle clients."""
    from vinet_lightning.logs.topics import load_topic_map
    from vinet_lightning.runtime.dds_bus import DdsBus
    from vinet_lightning.runtime.dds_node import DdsNode
    from vinet_lightning.runtime.node_core import NodeCore

    os.environ.pop("CYCLONEDDS_URI", None)
    domain = 140 + os.getpid() % 80
    bus = DdsBus(domain)
    tmap = load_topic_map("default")
    node = DdsNode(bus, lambda: NodeCore(robot_bundle, settings, tmap, threaded=True))
    stop = threading.Event()
    th = threading.Thread(target=node.spin, kwargs={"stop": stop.is_set}, daemon=True)
    th.start()
    probe = DdsBus(domain)
    probe.reader("pwm", "/cmd_pwm", "vinet_msgs/msg/TrackPwm")
    probe.reader("vel", "/cmd_vel", "geometry_msgs/msg/Twist")
    probe.reader("tev", "/vinet_terrain/transition_event", "lifecycle_msgs/msg/TransitionEvent")
    probe.reader("events", "/runtime/events", "std_msgs/msg/String")
    change = _Client(probe.dp, "vinet_terrain/change_state", ChangeReq, ChangeRep, 0xC0FFEE)
    get = _Client(probe.dp, "vinet_terrain/get_state", GetReq, GetRep, 0xBEEF)
    got: dict[str, list] = {k: [] for k in probe.readers}

    def drain(seconds: float) -> None:
        t_end = time.time() + seconds
        while time.time() < t_end:
            probe.wait(0.05)
            for k in got:
                got[k] += [(time.time_ns(), m) for m in probe.take(k)]

    yield node, change, get, got, drain
    stop.set()
    th.join(30)
    node.close()
    probe.close()
    bus.close()


def test_lifecycle_services_and_no_command_unless_active(managed, tmp_path):
    import json

    node, change, get, got, drain = managed
    assert get.call().current_state.label == "unconfigured"
    # a refused transition: success false, an event naming the state
    rep = change.call(transition=Transition(id=3, label="activate"))
    assert rep.success is False and node.state == "unconfigured"
    drain(0.5)
    refused = [json.loads(m.data) for _, m in got["events"]]
    assert any(
        e["kind"] == "transition_refused" and "from state 'unconfigured'" in e["detail"]
        for e in refused
    ), refused
    assert change.call(transition=Transition(id=1, label="configure")).success is True
    assert get.call().current_state.id == 2  # inactive
    drain(1.5)
    assert not got["pwm"] and not got["vel"], "a command before activate"
    assert change.call(transition=Transition(id=0, label="activate")).success is True  # by label
    assert get.call().current_state.label == "active"
    drain(1.5)
    assert len(got["pwm"]) >= 10 and len(got["vel"]) >= 10  # ~20 Hz while active
    n_before = node.zero_commands
    rep = change.call(transition=Transition(id=4, label="deactivate"))
    t_reply = time.time_ns()
    assert rep.success is True and node.state == "inactive"
    assert node.zero_commands == n_before + 1  # one zero command on deactivate
    drain(1.5)
    late = [m for t, m in got["pwm"] if t > t_reply + 200_000_000]
    assert not late, f"{len(late)} command(s) after deactivate"
    last_pwm, last_vel = got["pwm"][-1][1], got["vel"][-1][1]
    assert (last_pwm.left, last_pwm.right) == (0.0, 0.0)
    assert (last_vel.linear.x, last_vel.angular.z) == (0.0, 0.0)
    # the transition events, start -> transition state -> goal, on ~/transition_event
    hops = [(m.start_state.label, m.goal_state.label) for _, m in got["tev"]]
    for hop in [("unconfigured", "configuring"), ("configuring", "inactive"),
                ("activating", "active"), ("deactivating", "inactive")]:  # fmt: skip
        assert hop in hops, hops
    assert change.call(transition=Transition(id=6, label="shutdown")).success is True
    assert node.state == "finalized"
    _decode_in_rosbags([m for _, m in got["tev"]], tmp_path)


def _decode_in_rosbags(events, tmp_path):
    """The TransitionEvents as taken off the wire, through an MCAP, read back by rosbags."""
    from mcap_ros2.writer import Writer
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    from vinet_lightning.msgs import MSGDEFS
    from vinet_lightning.runtime.dds_types import message_dict

    typ = "lifecycle_msgs/msg/TransitionEvent"
    path = tmp_path / "tev.mcap"
    with path.open("wb") as fh:
        w = Writer(fh)
        schema = w.register_msgdef(typ, MSGDEFS[typ])
        for k, m in enumerate(events):
            w.write_message(
                "/vinet_terrain/transition_event", schema, message_dict(typ, m), log_time=k
            )
        w.finish()
    with AnyReader([path], default_typestore=get_typestore(Stores.ROS2_HUMBLE)) as reader:
        back = [reader.deserialize(raw, c.msgtype) for c, _, raw in reader.messages()]
    assert [(b.transition.id, b.goal_state.label) for b in back] == [
        (m.transition.id, m.goal_state.label) for m in events
    ]
    assert back and all(b.timestamp > 0 for b in back)


def test_activate_with_a_bad_bundle_is_one_error_and_no_command(tmp_path):
    import subprocess
    import sys

    env = dict(os.environ, OMP_NUM_THREADS="1")
    env.pop("CYCLONEDDS_URI", None)
    missing = tmp_path / "no_bundle"
    out = subprocess.run(
        [sys.executable, "-m", "vinet_lightning.runtime.dds_node", "--bundle", str(missing),
         "--activate", "--domain", str(30 + os.getpid() % 60), "--duration", "1"],
        capture_output=True, text=True, timeout=180, env=env,
    )  # fmt: skip
    assert out.returncode == 2, out.stdout + out.stderr
    assert "lifecycle configure" in out.stderr and str(missing) in out.stderr
    assert "configured:" not in out.stdout  # it never got as far as subscribing
