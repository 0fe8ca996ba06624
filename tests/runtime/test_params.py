"""The node's ROS 2 parameters file: the example in docs/ros2.md loads as it stands, the
defaults round-trip through ``--print-params``, and bad files are one error naming the key, before
the node exists (it commands nothing)."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from vinet_lightning.errors import ConfigError
from vinet_lightning.runtime.node_params import NodeParams, load_params, params_yaml
from vinet_lightning.runtime.settings import RuntimeSettings

DOC = Path(__file__).resolve().parents[2] / "docs" / "ros2.md"


def _doc_example() -> str:
    m = re.search(r"<!-- params-example -->\n```yaml\n(.*?)```", DOC.read_text(), re.S)
    assert m, "docs/ros2.md has no params-example block"
    return m.group(1)


def test_the_example_in_the_docs_loads(tmp_path):
    f = tmp_path / "vinet_terrain.yaml"
    f.write_text(_doc_example())
    p = load_params(f)
    assert p.bundle == "dist/vinet-v1" and p.topics == "" and p.image_type == ""
    assert p.runtime == RuntimeSettings(step_budget_s=0.0)  # the documented values: the defaults


def test_print_params_writes_the_defaults_in_the_ros2_form(tmp_path):
    out = subprocess.run(
        [sys.executable, "-m", "vinet_lightning.runtime.dds_node", "--print-params"],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr
    doc = yaml.safe_load(out.stdout)
    assert list(doc) == ["/vinet_terrain"] and list(doc["/vinet_terrain"]) == ["ros__parameters"]
    assert (
        None not in doc["/vinet_terrain"]["ros__parameters"]["runtime"].values()
    )  # ROS 2: no null
    f = tmp_path / "p.yaml"
    f.write_text(out.stdout)
    assert load_params(f) == NodeParams(runtime=RuntimeSettings(step_budget_s=0.0))
    assert out.stdout == params_yaml()


def test_every_node_block_and_partial_files(tmp_path):
    f = tmp_path / "p.yaml"
    f.write_text("/**:\n  ros__parameters:\n    bundle: b.tar.gz\n    runtime: {threads: 2}\n")
    p = load_params(f)
    assert p.bundle == "b.tar.gz" and p.runtime.threads == 2
    assert p.runtime.sensor_timeout_s == RuntimeSettings().sensor_timeout_s  # the rest: defaults


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("/vinet_terrain:\n  ros__parameters:\n    bundel: x\n", r"unknown field\(s\) bundel"),
        (
            "/vinet_terrain:\n  ros__parameters:\n    runtime: {sensor_timeout_s: fast}\n",
            r"ros__parameters\.runtime\.sensor_timeout_s: expected a number",
        ),
        (
            "/vinet_terrain:\n  ros__parameters:\n    runtime: {sensr: 1}\n",
            r"runtime: unknown.*sensr",
        ),
        ("/vinet_terrain:\n  ros__parameters:\n    image_type: jpeg\n", "image_type"),
        ("/other_node:\n  ros__parameters: {}\n", r"starts with `/vinet_terrain:` or `/\*\*:`"),
        ("/vinet_terrain:\n  bundle: x\n", "ros__parameters"),
    ],
)
def test_a_bad_file_is_one_error_naming_the_key(tmp_path, text, match):
    f = tmp_path / "bad.yaml"
    f.write_text(text)
    with pytest.raises(ConfigError, match=match) as e:
        load_params(f)
    assert str(f) in str(e.value)


def test_the_node_refuses_a_bad_file_before_it_joins_the_graph(tmp_path):
    f = tmp_path / "bad.yaml"
    f.write_text("/vinet_terrain:\n  ros__parameters:\n    runtime: {threads: many}\n")
    out = subprocess.run(
        [sys.executable, "-m", "vinet_lightning.runtime.dds_node", "--params", str(f)],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert out.returncode == 2
    assert "runtime.threads" in out.stderr and "dds node" not in out.stdout  # no participant
