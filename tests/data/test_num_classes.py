"""num_classes comes from the terrain catalog + split: a network that leaves it to the data
(conf/model/vinet.yaml: null) gets the datamodule's; one that states an agreeing number is
accepted; a disagreeing one is one ConfigError naming both numbers, the catalog and the split."""

from __future__ import annotations

import dataclasses

import pytest

from vinet_lightning.config import conf_path, load_yaml
from vinet_lightning.config import from_dict as typed
from vinet_lightning.data.datamodule import VINetDataModule
from vinet_lightning.errors import ConfigError
from vinet_lightning.lit.module import VINetModule
from vinet_lightning.models.config import VINetConfig


@pytest.fixture(scope="module")
def dm5(synth_dataset, synth_cache):
    dm = VINetDataModule(
        str(synth_dataset),
        cache_dir=synth_cache,
        split="cls5",
        block_s=4.0,
        guard_s=2.0,
        batch_size=16,
        num_workers=0,
    )
    dm.setup("fit")
    return dm


def _net(**kw) -> VINetConfig:
    net = typed(VINetConfig, load_yaml(conf_path("model", "vinet.yaml"))["model"]["net"], "net")
    return dataclasses.replace(net, backbone="test_efficientnet", **kw)


def test_the_yamls_leave_num_classes_to_the_data():
    assert _net().num_classes is None
    for name in ("cls5", "cls11", "borealtc"):
        exp = load_yaml(conf_path("experiment", f"{name}.yaml"))
        assert "num_classes" not in ((exp.get("model") or {}).get("net") or {}), name


@pytest.mark.parametrize("stated", [None, 5])
def test_the_network_takes_the_datamodules_classes(dm5, stated):
    module = VINetModule(_net(num_classes=stated))
    assert module.net is None  # built at setup, from the data
    module._build_from_data(dm5)
    assert module.net_config.num_classes == dm5.num_classes == 5
    assert module.hparams["net"]["num_classes"] == 5
    assert module.net.head[-1].out_features == 5


def test_a_disagreeing_num_classes_is_refused_naming_both_and_the_catalog_and_split(dm5):
    module = VINetModule(_net(num_classes=11))
    with pytest.raises(ConfigError) as info:
        module._build_from_data(dm5)
    msg = str(info.value)
    assert msg.startswith("model.net.num_classes is 11, but data (VINetDataModule)")
    assert "terrain catalog 'paper'" in msg and "split 'cls5'" in msg and "has 5 classes" in msg
    assert module.net is None  # refused before the network was built
