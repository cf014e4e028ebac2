"""Shared fixtures: tiny generated scenes, cached per test session."""

from __future__ import annotations

from pathlib import Path

import pytest

FIXTURES = Path(__file__).parent / "fixtures"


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
