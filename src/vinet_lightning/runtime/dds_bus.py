"""ROS 2 on Cyclone DDS without ROS: a participant on one interface, ROS 2 topics and QoS.

What ``rmw_cyclonedds_cpp`` puts on the wire, so that a ROS 2 system on the same domain talks to
us: topic ``/x`` is ``rt/x``, types are ``pkg::msg::dds_::Name_`` (``runtime/dds_types.py``), CDR
(XCDR1). QoS as ROS 2's defaults: sensors as ``qos_profile_sensor_data`` (best effort, keep last
5), everything else as the default profile (reliable, keep last 10), ``/tf_static`` transient
local. Services as rmw_cyclonedds maps them (``dds_types.dds_service_topics``): a server reads
``rq/<service>Request`` and writes ``rr/<service>Reply``, a client the other way round, both
with the default profile. The participant binds one network interface (``lo`` by default: the robot's own ROS 2
graph) with unicast discovery to its peers and no multicast, unless ``CYCLONEDDS_URI`` names a
configuration of the user's own.
"""

from __future__ import annotations

import os
from typing import Any

from vinet_lightning.errors import UserError
from vinet_lightning.runtime.dds_types import dds_service_topics, dds_topic, dds_type

__all__ = ["QOS", "DdsBus", "domain_config"]

#: QoS profile per ROS 2 convention: name -> (reliable, depth, transient_local)
QOS = {
    "sensor": (False, 5, False),  # rclcpp's qos_profile_sensor_data
    # our sensor readers: best effort too (so they match any publisher), a deeper history so a
    # long control step loses no IMU sample (history is not part of QoS matching)
    "sensor_in": (False, 200, False),
    "default": (True, 10, False),  # rclcpp's default (reliable, volatile, keep last 10)
    "static": (True, 1, True),  # /tf_static: transient local, latched
}


def domain_config(interface: str = "lo", peers: tuple[str, ...] = ("127.0.0.1",)) -> str:
    """Cyclone DDS XML: one interface, no multicast, unicast discovery to ``peers``."""
    p = "".join(f'<Peer address="{a}"/>' for a in peers)
    return (
        "<CycloneDDS><Domain><General><Interfaces>"
        f'<NetworkInterface name="{interface}"/></Interfaces>'
        "<AllowMulticast>false</AllowMulticast></General>"
        f"<Discovery><Peers>{p}</Peers><ParticipantIndex>auto</ParticipantIndex>"
        "<MaxAutoParticipantIndex>60</MaxAutoParticipantIndex></Discovery>"
        "</Domain></CycloneDDS>"
    )


_DOMAINS: dict[int, Any] = {}  # one configured Domain per id and process, shared by participants


def _qos(profile: str) -> Any:
    from cyclonedds.qos import Policy, Qos

    reliable, depth, latched = QOS[profile]
    return Qos(
        Policy.Reliability.Reliable(0) if reliable else Policy.Reliability.BestEffort,
        Policy.History.KeepLast(depth),
        Policy.Durability.TransientLocal if latched else Policy.Durability.Volatile,
        Policy.DataRepresentation(use_cdrv0_representation=True),  # XCDR1, what ROS 2 sends
    )


class DdsBus:
    """One DDS participant with ROS 2 named readers and writers (``reader``/``writer`` by ROS
    topic and type), and a wait set over the readers."""

    def __init__(
        self, domain_id: int = 0, interface: str = "lo", peers: tuple[str, ...] = ("127.0.0.1",)
    ) -> None:
        from cyclonedds.core import DDSException, WaitSet
        from cyclonedds.domain import Domain, DomainParticipant

        if not 0 <= domain_id <= 232:
            raise UserError(f"--domain {domain_id}: a ROS 2 domain id is 0..232 (ROS_DOMAIN_ID)")
        self.config = None if os.environ.get("CYCLONEDDS_URI") else domain_config(interface, peers)
        try:
            if self.config and domain_id not in _DOMAINS:
                _DOMAINS[domain_id] = Domain(domain_id, self.config)
            self.dp = DomainParticipant(domain_id)
        except DDSException as exc:
            where = "CYCLONEDDS_URI" if self.config is None else f"interface {interface!r}"
            raise UserError(
                f"Cyclone DDS: cannot create a participant on domain {domain_id} "
                f"({where}): {exc}; check the interface name (`ip link`) or the "
                "configuration"
            ) from None
        self.domain_id = domain_id
        self.ws = WaitSet(self.dp)
        self.readers: dict[str, Any] = {}
        self.writers: dict[str, Any] = {}
        self.servers: dict[str, tuple[Any, Any]] = {}  # key -> (request reader, reply writer)
        self.clients: dict[str, tuple[Any, Any]] = {}  # key -> (request writer, reply reader)
        self._topics: dict[str, Any] = {}
        self._conds: list[Any] = []

    def _topic(self, dds_name: str, ros_type: str) -> Any:
        from cyclonedds.topic import Topic

        if dds_name not in self._topics:
            self._topics[dds_name] = Topic(self.dp, dds_name, dds_type(ros_type))
        return self._topics[dds_name]

    def _reader(self, dds_name: str, ros_type: str, profile: str) -> Any:
        from cyclonedds.core import InstanceState, ReadCondition, SampleState, ViewState
        from cyclonedds.sub import DataReader

        r = DataReader(self.dp, self._topic(dds_name, ros_type), qos=_qos(profile))
        cond = ReadCondition(r, SampleState.NotRead | ViewState.Any | InstanceState.Any)
        self.ws.attach(cond)
        self._conds.append(cond)
        return r

    def _writer(self, dds_name: str, ros_type: str, profile: str) -> Any:
        from cyclonedds.pub import DataWriter

        return DataWriter(self.dp, self._topic(dds_name, ros_type), qos=_qos(profile))

    def reader(self, key: str, ros_topic: str, ros_type: str, profile: str = "default") -> Any:
        """A reader of ``ros_topic`` (``/imu/data``) of ``ros_type`` under ``key``."""
        self.readers[key] = self._reader(dds_topic(ros_topic), ros_type, profile)
        return self.readers[key]

    def writer(self, key: str, ros_topic: str, ros_type: str, profile: str = "default") -> Any:
        """A writer of ``ros_topic`` of ``ros_type`` under ``key``."""
        self.writers[key] = self._writer(dds_topic(ros_topic), ros_type, profile)
        return self.writers[key]

    def server(self, key: str, ros_service: str, srv_type: str) -> None:
        """Serve ``ros_service`` (``/vinet_terrain/change_state``) of ``srv_type``
        (``lifecycle_msgs/srv/ChangeState``): its request reader and reply writer."""
        rq, rr = dds_service_topics(ros_service)
        self.servers[key] = (
            self._reader(rq, f"{srv_type}_Request", "default"),
            self._writer(rr, f"{srv_type}_Response", "default"),
        )

    def client(self, key: str, ros_service: str, srv_type: str) -> None:
        """A client of ``ros_service``: its request writer and reply reader."""
        rq, rr = dds_service_topics(ros_service)
        self.clients[key] = (
            self._writer(rq, f"{srv_type}_Request", "default"),
            self._reader(rr, f"{srv_type}_Response", "default"),
        )

    def wait(self, timeout_s: float) -> None:
        """Block until a reader has data or ``timeout_s`` passes."""
        self.ws.wait(max(0, int(timeout_s * 1e9)))

    def take(self, key: str, n: int = 64) -> list[Any]:
        """The valid samples waiting on a reader (each with ``sample_info``)."""
        r = self.readers[key] if key in self.readers else self._service_reader(key)
        typ = r.topic.data_type
        return [s for s in r.take(N=n) if isinstance(s, typ)]

    def _service_reader(self, key: str) -> Any:
        return self.servers[key][0] if key in self.servers else self.clients[key][1]

    def matched(self, key: str) -> int:
        """How many remote writers (for a reader key) or readers (for a writer key) match."""
        if key in self.readers:
            return int(self.readers[key].get_subscription_matched_status().current_count)
        return int(self.writers[key].get_publication_matched_status().current_count)

    def close(self) -> None:
        """Delete the participant and everything in it."""
        for c in self._conds:
            try:
                self.ws.detach(c)
            except Exception:
                pass
        self.readers.clear()
        self.writers.clear()
        self.servers.clear()
        self.clients.clear()
        self._topics.clear()
        self.dp = self.ws = None
