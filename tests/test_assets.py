"""Procedural furniture and apartments: deterministic, valid, non-overlapping, truth that matches PyBullet."""

from __future__ import annotations

import json
import math
from itertools import combinations

import numpy as np
import pytest

from houseditto.assets.apartment import SPLIT_SEED_BASE, generate_apartment, split_seed, write_apartment
from houseditto.assets.furniture import ARTICULATED, CATEGORIES, build
from houseditto.assets.scene_spec import load_scene
from houseditto.conventions import axis_angle_error
from houseditto.sim.world import PyBulletWorld


@pytest.mark.parametrize("category", list(CATEGORIES))
def test_every_category_is_deterministic_and_varied(category):
    a, b, c = build(category, 7), build(category, 7), build(category, 8)
    assert a.to_urdf() == b.to_urdf()
    assert a.to_urdf() != c.to_urdf()
    assert bool(a.joints) == CATEGORIES[category].articulated
    for j in a.joints:
        assert j.lower == 0.0 < j.upper  # every part opens with a positive joint value


def test_handle_styles_hinge_sides_and_limits_vary_across_seeds():
    sides, no_handle, uppers = set(), 0, []
    for seed in range(30):
        m = build("base_cabinet", seed)
        for j in m.joints:
            if j.joint_type == "revolute":
                sides.add(j.axis[2])
                uppers.append(j.upper)
        no_handle += sum(len(lk.boxes) == 1 for lk in m.links[1:] if lk.name.startswith("door"))
    assert sides == {-1.0, 1.0}
    assert no_handle > 0
    assert np.ptp(uppers) > np.deg2rad(15)


@pytest.mark.parametrize("category", ARTICULATED)
def test_generator_truth_matches_the_loaded_urdf(category, object_scene_factory):
    path = object_scene_factory(category, 3)
    truth = json.loads((path.parent / "ground_truth.json").read_text())["joints"]
    with PyBulletWorld(load_scene(path)) as world:
        assert len(world.joints) == len(truth) > 0
        for j, t in zip(world.joints, truth):
            assert j.name == t["name"] and j.joint_type == t["joint_type"] and j.category == category
            assert np.rad2deg(axis_angle_error(j.axis, t["axis"])) < 1e-4
            np.testing.assert_allclose(j.pivot, t["pivot"], atol=1e-5)
            np.testing.assert_allclose(j.part_centre, t["part_centre"], atol=1e-5)
            assert j.upper == pytest.approx(t["upper"], abs=1e-5)  # URDF keeps 6 significant digits


@pytest.mark.parametrize("category", [c for c in ARTICULATED if c != "sliding_wardrobe"])
def test_parts_open_outwards_not_through_their_carcass(category, object_scene_factory):
    """At the upper limit every part has moved out of (or up from) its closed place, never inwards."""
    with PyBulletWorld(load_scene(object_scene_factory(category, 5))) as world:
        body = world.bodies[-1]

        def boxes():
            world.refresh_collision()
            return [np.array(world.pb.getAABB(body, j.link_index, physicsClientId=world.cid)) for j in world.joints]

        closed = boxes()
        world.set_joint_positions([j.upper for j in world.joints])
        for j, (c_lo, c_hi), (lo, hi) in zip(world.joints, closed, boxes()):
            if j.child_link.startswith("lid"):
                assert hi[2] > c_hi[2] + 0.2, j.name
            else:  # fronts face +x: the part leaves the carcass front, nothing goes behind it
                assert hi[0] > c_hi[0] + 0.2 and lo[0] > c_lo[0] - 0.05, j.name
                if j.joint_type == "prismatic":
                    assert lo[0] > c_lo[0] + 0.1, j.name


def test_split_seeds_never_overlap():
    seeds = {s: {split_seed(s, i) for i in (0, 1, 999_999)} for s in SPLIT_SEED_BASE}
    for a, b in combinations(seeds, 2):
        assert not seeds[a] & seeds[b]
    with pytest.raises(ValueError):
        split_seed("train", 1_000_000)


def test_apartments_have_1_to_6_rooms_and_5_to_40_parts():
    rooms_seen = set()
    for seed in range(12):
        rooms, placed, _ = generate_apartment(seed)
        n_parts = sum(len(p.model.joints) for p in placed)
        rooms_seen.add(len(rooms))
        assert 1 <= len(rooms) <= 6
        assert 5 <= n_parts <= 40, (seed, n_parts)
    assert len(rooms_seen) >= 4
    for n in (1, 6):
        assert len(generate_apartment(99, n_rooms=n)[0]) == n


@pytest.mark.parametrize("seed", [0, 3, 4])
def test_furniture_does_not_interpenetrate(seed, tmp_path):
    _, placed, _ = generate_apartment(seed)
    for a, b in combinations(placed, 2):
        overlap = np.minimum(a.hi, b.hi) - np.maximum(a.lo, b.lo)
        assert not np.all(overlap > 0.005), (a.model.name, b.model.name, overlap)
    path = write_apartment(seed, tmp_path)
    with PyBulletWorld(load_scene(path)) as world:  # PyBullet agrees: no penetrating contacts
        world.refresh_collision()
        deepest = min((c[8] for c in world.pb.getContactPoints(physicsClientId=world.cid)), default=0.0)
        assert deepest > -0.005


def test_apartment_scene_round_trips_through_scene_json(tmp_path):
    path = write_apartment(5, tmp_path)
    spec = load_scene(path)
    truth = json.loads((tmp_path / "ground_truth.json").read_text())["joints"]
    assert spec.meta["seed"] == 5 and spec.meta["rooms"]
    with PyBulletWorld(spec) as world:
        assert [j.name for j in world.joints] == [t["name"] for t in truth]
        assert all(math.isfinite(j.upper) for j in world.joints)
