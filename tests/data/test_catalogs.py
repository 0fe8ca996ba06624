"""Terrain catalogs: loading, bad input, the paper's splits sample for sample, by_log splits."""

from __future__ import annotations

import hashlib
from collections import Counter

import numpy as np
import pytest
import yaml

from vinet_lightning.config import conf_path, load_yaml
from vinet_lightning.data.splits import NONE, TEST, TRAIN, VAL, SplitSpec, assign_splits
from vinet_lightning.errors import ConfigError
from vinet_lightning.terrains import TerrainCatalog, default_catalog, load_catalog

KNOWN_TERRAINS = default_catalog().known  # the default catalog's lists
NAV_ONLY_TERRAINS = default_catalog().nav_only
PERCEPTION_TERRAINS = default_catalog().classified


def _write(tmp_path, doc, name="cat.yaml"):
    path = tmp_path / name
    path.write_text(yaml.safe_dump(doc), "utf-8")
    return path


def test_paper_catalog_is_the_default_and_holds_the_benchmark():
    cat = load_catalog()
    assert cat.name == "paper" and cat.known == KNOWN_TERRAINS
    assert cat.classified == PERCEPTION_TERRAINS and len(cat.classified) == 11
    assert cat.nav_only == NAV_ONLY_TERRAINS == ("artificial_grass",)
    assert cat.role("asphalt") == "unknown" and cat.role("gravel") is None
    assert cat.color("grass").startswith("#")
    # a catalog reads back from its dict (checkpoints, controllers.json)
    assert TerrainCatalog.from_dict(cat.to_dict(), "x").terrains == cat.terrains


def test_catalog_by_path_and_the_shipped_example(tmp_path):
    p = _write(tmp_path, {"name": "rover", "known": ["gravel", "sand"], "unknown": ["snow"]})
    cat = load_catalog(str(p))
    assert cat.known == ("gravel", "sand") and cat.unknown == ("snow",) and cat.nav_only == ()
    ex = load_catalog("example_myrobot")
    assert ex.known == ("gravel", "grass", "asphalt") and ex.unknown == ("sand",)


@pytest.mark.parametrize(
    ("doc", "message"),
    [
        (
            {"name": "r", "known": ["a", "b"], "unknown": ["b"]},
            "b cannot be both known and unknown",
        ),
        ({"name": "r", "known": ["a"]}, "`known` needs at least 2 terrains"),
        ({"name": "r", "known": ["a", "a", "b"]}, "`known` lists a more than once"),
        ({"name": "r", "known": ["a", "b"], "nav": ["c"]}, "unknown field(s) nav"),
        ({"known": ["a", "b"]}, "`name` must be a non-empty string"),
        ({"name": "r", "known": "a, b"}, "`known` must be a list of terrain names"),
        ({"name": "r", "known": ["a", "b"], "colors": {"c": "#fff"}}, "`colors` names c"),
    ],
)
def test_bad_catalogs_name_the_file_and_field(tmp_path, doc, message):
    p = _write(tmp_path, doc)
    with pytest.raises(ConfigError) as info:
        load_catalog(str(p))
    assert message in str(info.value) and str(p) in str(info.value)


def test_unknown_catalog_name_lists_the_available_ones():
    with pytest.raises(ConfigError, match=r"no .*conf/terrains/nope.yaml; available: .*paper"):
        load_catalog("nope")


def test_lacking_terrains_are_listed_with_counts_or_returned():
    cat = load_catalog()
    with pytest.raises(
        ConfigError, match=r"lacks terrains found in the logs: gravel \(7 samples\)"
    ):
        cat.lacking({"gravel": 7, "grass": 3})
    assert cat.lacking({"gravel": 7, "grass": 3, "": 2}, "drop") == {"gravel": 7}


def test_topic_map_example_for_float32multiarray_is_valid_yaml():
    """The commented example in the default topic map parses when a user uncomments it."""
    text = conf_path("data", "topics", "default.yaml").read_text("utf-8")
    (line,) = [ln for ln in text.splitlines() if "Float32MultiArray: pwm_fields:" in ln]
    example = line.split("Float32MultiArray:", 1)[1].split("(quoted", 1)[0]
    assert yaml.safe_load(example) == {"pwm_fields": ["data[0]", "data[1]"]}
    assert load_yaml(conf_path("data", "topics", "default.yaml"))["pwm_fields"] == ["left", "right"]


# -- splits ------------------------------------------------------------------------------------
def _synthetic_index(seed=7):
    """30 logs of 1-3 segments over the 12 paper terrains (some with time gaps)."""
    rng = np.random.default_rng(seed)
    names = list(PERCEPTION_TERRAINS) + list(NAV_ONLY_TERRAINS)
    logs, ts, ters = [], [], []
    for lg in range(30):
        t = 0.0
        for _ in range(rng.integers(1, 4)):
            ter = names[rng.integers(len(names))]
            n = int(rng.integers(20, 120))
            tt = t + np.cumsum(rng.uniform(0.2, 0.6, n))
            if rng.random() < 0.2:
                tt[n // 2 :] += 15.0
            logs += [lg] * n
            ts += tt.tolist()
            ters += [ter] * n
            t = tt[-1] + 0.3
    return np.array(logs), np.array(ts), np.array(ters)


# sha256 (first 16 hex) of the split codes the paper-constant splitter (before catalogs, commit
# 803b709) gave on _synthetic_index(): the paper catalog must reproduce them sample for sample
PAPER_SPLITS = [
    ({"name": "cls5"}, "1a048d1410a6e89b"),
    ({"name": "cls11"}, "7d647d426e8a671e"),
    ({"name": "cls5", "folds": 5, "fold": 2, "seed": 3}, "91e83b2beab5a9b3"),
    ({"name": "cls11", "folds": 5, "fold": 4, "seed": 1}, "b3d4c73922b21c0f"),
    ({"name": "cls11", "block_s": 5, "guard_s": 2}, "5571cffe9ae1995f"),
]


@pytest.mark.parametrize(("kw", "digest"), PAPER_SPLITS)
def test_paper_catalog_reproduces_cls5_and_cls11_sample_for_sample(kw, digest):
    log_id, t, terrain = _synthetic_index()
    sp = assign_splits(log_id, t, terrain, SplitSpec(**kw), "paper")
    assert hashlib.sha256(sp.tobytes()).hexdigest()[:16] == digest
    # cls5 / cls11 are names of known_unknown / all_known over the paper catalog
    kind = {"cls5": "known_unknown", "cls11": "all_known"}[kw["name"]]
    same = assign_splits(log_id, t, terrain, SplitSpec(**{**kw, "name": kind}))
    assert np.array_equal(sp, same)


def test_a_foreign_catalog_splits_its_own_terrains(tmp_path):
    log_id, t, terrain = _synthetic_index()
    rename = {"mulch": "gravel", "soil": "sand", "asphalt": "snow"}
    terrain = np.array([rename.get(x, x) for x in terrain])
    cat = load_catalog(
        str(_write(tmp_path, {"name": "r", "known": ["gravel", "sand"], "unknown": ["snow"]}))
    )
    ku = assign_splits(log_id, t, terrain, SplitSpec("known_unknown"), cat)
    assert set(terrain[(ku == TRAIN) | (ku == VAL)]) == {"gravel", "sand"}
    assert set(terrain[ku == TEST]) == {"snow"}
    ak = assign_splits(log_id, t, terrain, SplitSpec("all_known"), cat)
    assert set(terrain[ak == TRAIN]) == set(terrain[ak == TEST]) == {"gravel", "sand", "snow"}
    assert set(terrain[ak != NONE]) == {"gravel", "sand", "snow"}  # the rest is not this robot's


def test_by_log_holds_out_whole_logs_stratified_by_terrain():
    log_id, t, terrain = _synthetic_index()
    spec = SplitSpec("by_log", seed=0)
    sp = assign_splits(log_id, t, terrain, spec)
    used = sp != NONE
    # every log lies in exactly one split: no leakage between time blocks of one log
    for lg in np.unique(log_id[used]):
        assert len(set(sp[used & (log_id == lg)].tolist())) == 1
    assert not np.isin(terrain[used], ["artificial_grass"]).any()  # nav-only: never classified
    frac = Counter(sp[used].tolist())
    assert 0.15 < frac[TEST] / used.sum() < 0.45 and frac[VAL] > 0 and frac[TRAIN] > frac[TEST]
    # stratified: every terrain with logs in 3+ logs reaches train and test
    for name in PERCEPTION_TERRAINS:
        logs_of = np.unique(log_id[terrain == name])
        if len(logs_of) >= 4:
            assert (sp[terrain == name] == TRAIN).any() and (sp[terrain == name] == TEST).any()


def test_by_log_folds_partition_the_logs():
    log_id, t, terrain = _synthetic_index()
    test_logs = []
    for fold in range(5):
        sp = assign_splits(log_id, t, terrain, SplitSpec("by_log", folds=5, fold=fold, seed=2))
        test_logs.append(set(log_id[sp == TEST].tolist()))
    for a in range(5):
        for b in range(a + 1, 5):
            assert not test_logs[a] & test_logs[b]
    classified = set(log_id[np.isin(terrain, PERCEPTION_TERRAINS)].tolist())
    assert set().union(*test_logs) == classified


def test_unknown_split_name_lists_the_kinds():
    with pytest.raises(ConfigError, match="known_unknown, all_known, by_log"):
        SplitSpec("cls7")
