"""The DDS node's ROS 2 parameters file: ``--params FILE``, ``--print-params``.

The ROS 2 form (``ros2 run … --ros-args --params-file FILE`` reads the same file)::

    /vinet_terrain:            # or /**: (every node)
      ros__parameters:
        bundle: dist/vinet-v1  # the robot bundle (folder or .tar.gz)
        topics: ""             # topic map (conf/data/topics/<name>.yaml or a path); "": the bundle's
        image_type: ""         # the camera topic's type; "": by its name (…/compressed)
        runtime:               # conf/runtime/default.yaml's settings
          sensor_timeout_s: 0.5
          …

An unknown key or a value of the wrong type is one ConfigError naming the file and the key;
nothing is configured then (the node stays unconfigured and commands nothing).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from vinet_lightning.config import from_dict
from vinet_lightning.errors import ConfigError
from vinet_lightning.runtime.settings import RuntimeSettings, load_runtime_settings

__all__ = ["NODE_NAME", "NodeParams", "load_params", "params_yaml"]

NODE_NAME = "vinet_terrain"
_IMAGE_TYPES = ("", "sensor_msgs/msg/CompressedImage", "sensor_msgs/msg/Image")


@dataclass(frozen=True)
class NodeParams:
    """What the node reads from its parameters (and the command line's flags override)."""

    bundle: str = ""
    """The robot bundle, a folder or .tar.gz (deploy's); needed to configure."""
    topics: str = ""
    """Topic map (conf/data/topics/<name>.yaml or a path); empty: the bundle's."""
    image_type: str = ""
    """The camera topic's type; empty: by its name (CompressedImage for …/compressed)."""
    runtime: RuntimeSettings = field(default_factory=load_runtime_settings)
    """The runtime settings (conf/runtime/default.yaml)."""

    def __post_init__(self) -> None:
        if self.image_type not in _IMAGE_TYPES:
            raise ConfigError(f"image_type: {self.image_type!r} is not one of {_IMAGE_TYPES}")


def load_params(path: str | Path, node: str = NODE_NAME) -> NodeParams:
    """NodeParams from a ROS 2 parameters YAML: the ``/<node>:`` block, else ``/**:``, then
    ``ros__parameters:``; keys left out keep their defaults."""
    path = Path(path)
    try:
        doc = yaml.safe_load(path.read_text())
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read the parameters file: {exc.strerror}") from None
    except yaml.YAMLError as exc:
        raise ConfigError(f"{path}: not YAML: {exc}") from None
    keys = (f"/{node}", node, "/**")
    if not isinstance(doc, dict) or not any(k in doc for k in keys):
        raise ConfigError(
            f"{path}: a ROS 2 parameters file starts with `/{node}:` or `/**:` then "
            "`ros__parameters:` (see `python -m vinet_lightning.runtime.dds_node --print-params`)"
        )
    block = doc[next(k for k in keys if k in doc)]
    if not isinstance(block, dict) or set(block) != {"ros__parameters"}:
        raise ConfigError(f"{path}: /{node}: needs exactly one key, `ros__parameters:`")
    params = block["ros__parameters"] or {}
    if not isinstance(params, dict):
        raise ConfigError(f"{path}: ros__parameters: expected a mapping of parameters")
    defaults = dataclasses.asdict(NodeParams())
    merged: dict[str, Any] = {**defaults, **params}
    if isinstance(params.get("runtime"), dict):
        merged["runtime"] = {**defaults["runtime"], **params["runtime"]}
    return from_dict(NodeParams, merged, f"{path}: ros__parameters")


def params_yaml(params: NodeParams | None = None, node: str = NODE_NAME) -> str:
    """The parameters (default: the defaults) as a ROS 2 parameters file."""
    d = dataclasses.asdict(params or NodeParams())
    # ROS 2 parameters have no null: a step budget of 0 is the control period, as None is
    d["runtime"] = {k: 0.0 if v is None else v for k, v in d["runtime"].items()}
    body = {f"/{node}": {"ros__parameters": d}}
    return (
        "# ROS 2 parameters of the vinet_terrain node (python -m vinet_lightning.runtime.dds_node"
        " --params FILE)\n" + yaml.safe_dump(body, sort_keys=False)
    )
