"""Shared fixtures: tiny generated scenes, cached per test session."""

from __future__ import annotations

from pathlib import Path

import pytest

FIXTURES = Path(__file__).parent / "fixtures"
BENCHMARKS = Path(__file__).resolve().parents[1] / "benchmarks"


def load_benchmark(name: str):
    """The script ``benchmarks/<name>.py`` as a module (its folder on ``sys.path``: the scripts import
    each other)."""
    import importlib.util
    import sys

    if str(BENCHMARKS) not in sys.path:
        sys.path.insert(0, str(BENCHMARKS))
    spec = importlib.util.spec_from_file_location(name, BENCHMARKS / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _tiny_collect_config():
    from dataclasses import replace

    from houseditto.data.exploration import CollectConfig
    from houseditto.sim.sensing import ObserveConfig, ScanConfig

    return replace(CollectConfig(), tries=30, max_parts=2, scan=ScanConfig(width=240, height=180, voxel_m=0.03),
                   observe=ObserveConfig(width=240, height=180))


TINY = _tiny_collect_config()
"""A collection config small enough for tests: 30 tries, 2 parts, low-resolution renders."""


@pytest.fixture(scope="session")
def object_scene_factory(tmp_path_factory):
    """``make(category, seed)`` → path of a one-object scene.json (written once per session)."""
    from houseditto.assets.apartment import write_object_scene

    cache: dict[tuple[str, int], Path] = {}

    def make(category: str, seed: int = 0) -> Path:
        key = (category, seed)
        if key not in cache:
            cache[key] = write_object_scene(category, seed, tmp_path_factory.mktemp(f"{category}_{seed}"))
        return cache[key]

    return make


@pytest.fixture(scope="session")
def one_room_apartment(tmp_path_factory) -> Path:
    from houseditto.assets.apartment import write_apartment

    return write_apartment(12345, tmp_path_factory.mktemp("apartment"), n_rooms=1)


@pytest.fixture(scope="session")
def mesh_scene() -> Path:
    """A user-style scene: OBJ meshes, gram-weight links, continuous hinge, fixed handle, no floor."""
    return FIXTURES / "mesh_cabinet" / "scene.json"


def one_room_seeds(n: int) -> list[int]:
    """The first ``n`` training scene seeds whose apartment has one room (small, fast scenes)."""
    from itertools import islice

    from houseditto.assets.apartment import generate_apartment, split_seed

    seeds = (split_seed("train", i) for i in range(200))
    return list(islice((s for s in seeds if len(generate_apartment(s)[0]) == 1), n))


@pytest.fixture(scope="session")
def dataset(tmp_path_factory):
    """A real two-scene training set (one-room apartments): (root, seeds, manifest)."""
    from houseditto.data.collect import collect

    seeds = one_room_seeds(2)
    root = tmp_path_factory.mktemp("train")
    return root, seeds, collect(root, "train", seeds, TINY, workers=1, progress=False)


# --- the property-based reader suite (tests/test_properties.py) counts the cases it runs -----------
PROPERTY_CASES = pytest.StashKey[dict]()


@pytest.fixture(scope="session")
def property_cases(request) -> dict:
    """Session counter of property-suite cases: ``{"cases": n, "clean_errors": k, "by_test": {...}}``;
    the total is printed in the terminal summary."""
    return request.config.stash.setdefault(PROPERTY_CASES, {"cases": 0, "clean_errors": 0, "by_test": {}})


def pytest_terminal_summary(terminalreporter, exitstatus, config):
    stats = config.stash.get(PROPERTY_CASES, None)
    if not stats or not stats["cases"]:
        return
    terminalreporter.write_sep("-", "property suite")
    for name, n in sorted(stats["by_test"].items()):
        terminalreporter.write_line(f"  {name}: {n} cases")
    terminalreporter.write_line(f"property suite: {stats['cases']} cases ran ({stats['clean_errors']} refused with "
                                f"InputFileError, {stats['cases'] - stats['clean_errors']} accepted and valid)")
