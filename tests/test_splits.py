"""The evaluation protocol's splits: disjoint seed ranges, a demo apartment outside them, and no
development default that reaches the sealed test split."""

from __future__ import annotations

import ast
import inspect
from itertools import combinations
from pathlib import Path

import pytest

from houseditto.assets.splits import (
    DEMO_SEED,
    DEVELOPMENT_SPLITS,
    SEALED_SPLIT,
    SPLIT_SEED_BASE,
    SPLIT_SIZE,
    check_not_sealed,
    split_of,
    split_seed,
)
from houseditto.errors import HousedittoError

ROOT = Path(__file__).resolve().parents[1]


def test_four_seed_ranges_are_disjoint_and_the_demo_is_in_none():
    assert set(SPLIT_SEED_BASE) == {"train", "val", "dev-test", "test"}
    ranges = {s: range(b, b + SPLIT_SIZE) for s, b in SPLIT_SEED_BASE.items()}
    for a, b in combinations(ranges, 2):
        ra, rb = ranges[a], ranges[b]
        assert ra.stop <= rb.start or rb.stop <= ra.start, (a, b)
    for s in SPLIT_SEED_BASE:
        assert split_of(split_seed(s, 0)) == s and split_of(split_seed(s, SPLIT_SIZE - 1)) == s
    assert split_of(DEMO_SEED) is None
    assert split_seed("dev-test", 0) == 2_000_000  # the old "test" seeds, now for debugging only
    with pytest.raises(ValueError):
        split_seed("test", SPLIT_SIZE)


def test_default_scene_is_the_demo_apartment_not_a_test_scene(tmp_path):
    import json

    from houseditto.pipeline.system import default_scene

    meta = json.loads(default_scene(tmp_path).read_text())["meta"]
    assert meta["seed"] == DEMO_SEED and split_of(meta["seed"]) != SEALED_SPLIT


def test_collectors_refuse_sealed_seeds(tmp_path):
    from houseditto.data.collect import collect
    from houseditto.data.verifier_data import VerifierDataConfig, collect_verifier_data

    check_not_sealed([split_seed("val", 3), DEMO_SEED], "ok")
    sealed = [split_seed("train", 0), split_seed("test", 7)]
    with pytest.raises(HousedittoError, match="sealed"):
        collect(tmp_path / "c", "train", sealed, workers=1, progress=False)
    with pytest.raises(HousedittoError, match="sealed"):
        collect_verifier_data(tmp_path / "v", "train", sealed, VerifierDataConfig(), workers=1, progress=False)
    assert not (tmp_path / "c").exists()  # refused before anything is written


def test_no_development_default_touches_the_sealed_split():
    from houseditto.cli import build_parser

    p = build_parser()
    for verb in ("collect", "collect-verifier", "scene"):
        sub = p._subparsers._group_actions[0].choices[verb]
        split = next(a for a in sub._actions if a.dest == "split")
        assert SEALED_SPLIT not in split.choices and split.default != SEALED_SPLIT, verb
        assert set(split.choices) == set(DEVELOPMENT_SPLITS)
    ev = next(a for a in p._subparsers._group_actions[0].choices["eval"]._actions if a.dest == "split")
    assert ev.default == "val" and SEALED_SPLIT in ev.choices  # eval alone may generate it, when asked
    # every split_seed call in the package and the benchmark scripts (the CLI aside) names a development split
    for path in [*ROOT.glob("src/houseditto/**/*.py"), *ROOT.glob("benchmarks/*.py")]:
        if path.name in ("splits.py", "commands.py"):
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Call) and getattr(node.func, "id", getattr(node.func, "attr", "")) == "split_seed":
                arg = node.args[0] if node.args else None
                assert isinstance(arg, ast.Constant) and arg.value in DEVELOPMENT_SPLITS, (path, ast.dump(node))


def test_training_and_collection_configs_hold_no_sealed_seed():
    """No config dataclass default of data/ or train/ names a seed in the sealed range."""
    import dataclasses
    import importlib

    for mod in ("houseditto.data.exploration", "houseditto.data.mining", "houseditto.data.verifier_data",
                "houseditto.train.affordance", "houseditto.train.articulation", "houseditto.train.verifier"):
        m = importlib.import_module(mod)
        for _, cls in inspect.getmembers(m, dataclasses.is_dataclass):
            try:
                values = dataclasses.asdict(cls())
            except TypeError:  # a dataclass with required fields: no defaults to check
                continue
            ints = [v for v in _leaves(values) if isinstance(v, int) and not isinstance(v, bool)]
            assert all(split_of(v) != SEALED_SPLIT for v in ints), (mod, cls.__name__)


def _leaves(d):
    for v in d.values() if isinstance(d, dict) else d:
        if isinstance(v, dict | list | tuple):
            yield from _leaves(v)
        else:
            yield v
