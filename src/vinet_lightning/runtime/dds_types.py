"""ROS 2 messages as Cyclone DDS types, made from the ``ros2msg`` definitions of ``msgs.py``.

ROS 2 over DDS (``rmw_cyclonedds_cpp``): the topic ``/x`` is the DDS topic ``rt/x`` and the type
``pkg/msg/Name`` is the DDS type ``pkg::msg::dds_::Name_``, serialized as plain CDR (XCDR1). A
service ``/s`` is two topics, ``rq/sRequest`` and ``rr/sReply``, of types
``pkg::srv::dds_::Name_Request_`` / ``_Response_``, each sample led by rmw_cyclonedds' request
header (``cdds_request_header_t {uint64_t guid; int64_t seq;}`` in rmw_cyclonedds_cpp's
src/serdata.hpp, github.com/ros2/rmw_cyclonedds): here the fields ``guid`` and ``seq``, which a
server copies from the request into its reply. The
definitions have one home (``vinet_lightning.msgs.MSGDEFS`` and ``SRVDEFS``, the text the MCAP
writer registers);
this module turns each into an ``IdlStruct`` with that type name, converts the message dicts of
``runtime/messages.py`` into instances, and writes ROS 2 ``.idl`` text for our own messages.
Instances have the standard field names, so ``runtime/messages.py`` reads them as it reads rclpy's
or rosbags' messages.
"""

from __future__ import annotations

import functools
import re
from typing import Any

from vinet_lightning.msgs import MSGDEFS, SRVDEFS

__all__ = [
    "dds_service_topics",
    "dds_topic",
    "dds_type",
    "dds_type_name",
    "idl_text",
    "make_message",
    "message_dict",
    "ros_type_name",
]

_PRIMS = {
    "bool": "bool", "byte": "uint8", "char": "uint8", "int8": "int8", "uint8": "uint8",
    "int16": "int16", "uint16": "uint16", "int32": "int32", "uint32": "uint32",
    "int64": "int64", "uint64": "uint64", "float32": "float32", "float64": "float64",
}  # fmt: skip
#: ROS 2 IDL spelling of each primitive (what rosidl generates from a .msg)
_IDL = {"bool": "boolean", "byte": "octet", "char": "uint8", "float32": "float",
        "float64": "double", "string": "string"}  # fmt: skip
_FIELD = re.compile(r"^(?P<type>[A-Za-z0-9_/]+)(?P<arr>\[(?P<bound><=)?(?P<n>\d*)\])?$")


def dds_topic(ros_topic: str) -> str:
    """ROS 2 topic ``/x/y`` → DDS topic ``rt/x/y``."""
    return "rt/" + ros_topic.lstrip("/")


def dds_service_topics(ros_service: str) -> tuple[str, str]:
    """ROS 2 service ``/n/s`` → its DDS request and reply topics (``rq/n/sRequest``,
    ``rr/n/sReply``), as rmw_cyclonedds names them."""
    s = ros_service.lstrip("/")
    return f"rq/{s}Request", f"rr/{s}Reply"


def dds_type_name(ros_type: str) -> str:
    """``pkg/msg/Name`` → ``pkg::msg::dds_::Name_`` (``pkg/srv/Name_Request`` →
    ``pkg::srv::dds_::Name_Request_``)."""
    pkg, kind, name = _full(ros_type).split("/")
    return f"{pkg}::{kind}::dds_::{name}_"


def ros_type_name(dds_name: str) -> str:
    """``pkg::msg::dds_::Name_`` → ``pkg/msg/Name`` (the inverse of :func:`dds_type_name`)."""
    parts = dds_name.split("::")
    if (
        len(parts) != 4
        or parts[1] not in ("msg", "srv")
        or parts[2] != "dds_"
        or not parts[3].endswith("_")
    ):
        raise ValueError(f"{dds_name!r} is not a ROS 2 DDS type name (pkg::msg::dds_::Name_)")
    return f"{parts[0]}/{parts[1]}/{parts[3][:-1]}"


def _full(name: str, pkg: str | None = None) -> str:
    """A message type reference in any ROS spelling → ``pkg/msg/Name``."""
    parts = name.split("/")
    if len(parts) == 1:
        if name == "Header":
            return "std_msgs/msg/Header"
        if pkg is None:
            raise ValueError(f"message type {name!r} needs its package")
        return f"{pkg}/msg/{name}"
    if len(parts) == 2:
        return f"{parts[0]}/msg/{parts[1]}"
    return name


@functools.cache
def _definitions() -> dict[str, list[tuple[str, str, str | None, bool]]]:
    """Every message type in ``MSGDEFS`` (and their dependencies) → fields (name, element type,
    array size: None scalar, '' unbounded, 'N' fixed, '<=N' bounded; element is a message)."""
    out: dict[str, list] = {}
    for top, text in {**MSGDEFS, **SRVDEFS}.items():
        sections = re.split(r"^=+\s*$", text, flags=re.M)
        for k, sec in enumerate(sections):
            lines = sec.strip().splitlines()
            name = top
            if k > 0:
                if not lines or not lines[0].startswith("MSG: "):
                    continue
                name = _full(lines[0][5:].strip())
                lines = lines[1:]
            if name in out:
                continue
            pkg = name.split("/")[0]
            fields = []
            for line in lines:
                line = line.split("#", 1)[0].strip()
                if not line:
                    continue
                typ, fname = line.split()[:2]
                if "=" in fname or "=" in typ:
                    continue  # a constant
                m = _FIELD.match(typ)
                if m is None:
                    raise ValueError(f"msgs.py: {name}: cannot read field {line!r}")
                base = m["type"]
                size = None if m["arr"] is None else (("<=" if m["bound"] else "") + m["n"])
                is_msg = base not in _PRIMS and base not in ("string", "wstring")
                fields.append((fname, _full(base, pkg) if is_msg else base, size, is_msg))
            if "/srv/" in name:  # rmw_cyclonedds' request header leads every request and reply
                fields = [("guid", "uint64", None, False), ("seq", "int64", None, False), *fields]
            out[name] = fields
    return out


@functools.cache
def dds_type(ros_type: str) -> type:
    """The ``IdlStruct`` class of a ROS 2 message type (``sensor_msgs/msg/Imu`` …), typename
    ``pkg::msg::dds_::Name_``; ValueError for a type ``msgs.py`` does not define."""
    from cyclonedds.idl import make_idl_struct
    from cyclonedds.idl import types as T

    name = _full(ros_type)
    defs = _definitions()
    if name not in defs:
        raise ValueError(
            f"no definition of {name} in vinet_lightning.msgs (known: {', '.join(sorted(MSGDEFS))})"
        )
    ann: dict[str, Any] = {}
    for fname, base, size, is_msg in defs[name]:
        el: Any = (
            dds_type(base)
            if is_msg
            else (
                str
                if base in ("string", "wstring")
                else bool
                if base == "bool"
                else getattr(T, _PRIMS[base])
            )
        )
        if size is not None:
            if size.startswith("<="):
                el = T.sequence[el, int(size[2:])]
            elif size:
                el = T.array[el, int(size)]
            else:
                el = T.sequence[el]
        ann[fname] = el
    return make_idl_struct(name.split("/")[-1], dds_type_name(name), ann)


def _default(base: str, size: str | None, is_msg: bool) -> Any:
    if size is not None:
        if size and not size.startswith("<="):
            return [_default(base, None, is_msg) for _ in range(int(size))]
        return []
    if is_msg:
        return make_message(base, {})
    if base in ("string", "wstring"):
        return ""
    if base == "bool":
        return False
    return 0.0 if base.startswith("float") else 0


def make_message(ros_type: str, fields: dict | None = None) -> Any:
    """An instance of :func:`dds_type` from a message dict (``runtime/messages.py``'s outputs,
    the CDR writer's form); missing fields take ROS 2's defaults (zeros, empty)."""
    name = _full(ros_type)
    fields = fields or {}
    kw = {}
    for fname, base, size, is_msg in _definitions()[name]:
        if fname not in fields:
            kw[fname] = _default(base, size, is_msg)
            continue
        v = fields[fname]
        if is_msg:
            v = [make_message(base, x) for x in v] if size is not None else make_message(base, v)
        elif size is not None:
            v = list(v)
        kw[fname] = v
    return dds_type(name)(**kw)


def message_dict(ros_type: str, msg: Any) -> dict:
    """Any message object with the standard field names (mcap_ros2's, rosbags', rclpy's, ours)
    → the dict :func:`make_message` takes, read field by field from the definition."""
    out = {}
    for fname, base, size, is_msg in _definitions()[_full(ros_type)]:
        v = getattr(msg, fname)
        if is_msg:
            v = [message_dict(base, x) for x in v] if size is not None else message_dict(base, v)
        elif size is not None:
            v = v.tolist() if hasattr(v, "tolist") else list(v)
        out[fname] = v
    return out


def idl_text(ros_type: str) -> str:
    """The ROS 2 ``.idl`` of one message type (rosidl's form: ``module pkg { module msg {``)."""
    name = _full(ros_type)
    pkg, _, short = name.split("/")
    incs, members = [], []
    for fname, base, size, is_msg in _definitions()[name]:
        if is_msg:
            bp, _, bn = base.split("/")
            incs.append(f'#include "{bp}/msg/{bn}.idl"')
            t = f"{bp}::msg::{bn}"
        else:
            t = _IDL.get(base, base)
        if size is None:
            members.append(f"      {t} {fname};")
        elif size.startswith("<="):
            members.append(f"      sequence<{t}, {size[2:]}> {fname};")
        elif size:
            members.append(f"      {t} {fname}[{size}];")
        else:
            members.append(f"      sequence<{t}> {fname};")
    head = "\n".join(sorted(set(incs)))
    body = "\n".join(members)
    return (f"// generated from vinet_lightning.msgs ({name}); rosidl builds the same from the "
            f".msg\n{head}\n\nmodule {pkg} {{\n  module msg {{\n    struct {short} {{\n{body}\n"
            "    };\n  };\n};\n")  # fmt: skip
