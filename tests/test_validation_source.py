"""The independent validation source: counts, loading, determinism, joints that open outward
without meeting their own carcass, and parts that open when the project's judge pulls them."""

from __future__ import annotations

import ast
import json
from pathlib import Path

import numpy as np
import pytest

from houseditto.assets.scene_spec import load_scene
from houseditto.conventions import quat_to_matrix, unit
from houseditto.sim.world import PyBulletWorld
from houseditto.validation_source import RECIPES, build_validation_set, write_scene

PACKAGE = Path(__file__).resolve().parents[1] / "src" / "houseditto" / "validation_source"
MIN_REV, MIN_PRI = np.deg2rad(30.0), 0.15


@pytest.fixture(scope="module")
def valset(tmp_path_factory):
    out = tmp_path_factory.mktemp("valset")
    return out, build_validation_set(out)


def _opening(joint) -> float:
    """The signed far limit (rad or m) relative to the closed state."""
    return joint.upper if abs(joint.upper) > abs(joint.lower) else joint.lower


def test_default_set_counts(valset):
    _, manifest = valset
    scenes = manifest["scenes"]
    assert len(scenes) >= 10 and manifest["total_joints"] >= 80
    assert max(o["joints"] for s in scenes for o in s["objects"] if o["category"] == "kitchen") >= 20
    cats = {o["category"] for s in scenes for o in s["objects"] if o["joints"]}
    assert {"cabinet", "wardrobe", "drawer_unit", "microwave", "refrigerator", "dishwasher", "oven", "chest",
            "desk", "sliding_cabinet", "kitchen"} <= cats
    assert all(not s.get("rooms") for s in scenes)


def test_every_scene_loads_confined_with_the_manifest_joints(valset):
    out, manifest = valset
    for entry in manifest["scenes"]:
        spec = load_scene(out / entry["path"], confine=True)
        assert "rooms" not in spec.meta and spec.objects[0].category == "floor"
        with PyBulletWorld(spec) as world:
            assert len(world.joints) == entry["joints"], entry["name"]
            for j, h in zip(world.joints, world.handles):
                info = world.pb.getJointInfo(h.body, h.joint, physicsClientId=world.cid)
                assert abs(np.linalg.norm(j.axis) - 1.0) < 1e-9
                assert min(abs(j.lower), abs(j.upper)) < 1e-9, j.name  # closed at one end of the range
                if j.is_prismatic:  # PyBullet scales prismatic travel by |axis|: these must be unit
                    assert abs(np.linalg.norm(info[13]) - 1.0) < 1e-6 and abs(_opening(j)) >= MIN_PRI, j.name
                else:
                    assert abs(_opening(j)) >= MIN_REV, j.name


def test_urdfs_use_other_conventions(valset):
    out, _ = valset
    text = "".join(p.read_text() for p in out.glob("scene_05/objects/*.urdf"))
    assert 'lower="-' in text and "<dynamics" in text and ".obj" in text and "<box" in text
    axes = [np.array(a.split('"')[0].split(), dtype=float) for a in text.split('<axis xyz="')[1:]]
    assert any(abs(np.linalg.norm(a) - 1.0) > 0.1 for a in axes) and any(a.min() < -0.5 for a in axes)


def test_same_seed_same_bytes(tmp_path):
    for name in ("a", "b"):
        write_scene(RECIPES[4], tmp_path / name, 123, "s")
    files = sorted(p.relative_to(tmp_path / "a") for p in (tmp_path / "a").rglob("*") if p.is_file())
    assert len(files) > 10
    for f in files:
        assert (tmp_path / "a" / f).read_bytes() == (tmp_path / "b" / f).read_bytes(), f
    write_scene(RECIPES[4], tmp_path / "c", 124, "s")
    assert (tmp_path / "c" / "scene.json").read_bytes() != (tmp_path / "a" / "scene.json").read_bytes()


# --- geometry at the open state: oriented collision boxes, separating-axis test ---------------------
def _boxes(world, body, link):
    pb, cid = world.pb, world.cid
    if link < 0:
        pos, orn = pb.getBasePositionAndOrientation(body, physicsClientId=cid)
    else:
        pos, orn = pb.getLinkState(body, link, computeForwardKinematics=True, physicsClientId=cid)[:2]
    r0 = quat_to_matrix(orn)
    return [(np.asarray(pos) + r0 @ np.asarray(d[5]), r0 @ quat_to_matrix(d[6]), np.asarray(d[3]) / 2)
            for d in pb.getCollisionShapeData(body, link, physicsClientId=cid) if d[2] == pb.GEOM_BOX]


def _penetration(a, b) -> float:
    """Overlap depth (m) of two oriented boxes along their least-overlapping axis (≤ 0: apart)."""
    (ca, ra, ha), (cb, rb, hb) = a, b
    axes = [ra[:, i] for i in range(3)] + [rb[:, i] for i in range(3)]
    axes += [np.cross(ra[:, i], rb[:, j]) for i in range(3) for j in range(3)]
    depth = np.inf
    for ax in axes:
        if np.linalg.norm(ax) > 1e-9:
            ax = ax / np.linalg.norm(ax)
            depth = min(depth, np.abs(ra.T @ ax) @ ha + np.abs(rb.T @ ax) @ hb - abs((cb - ca) @ ax))
    return float(depth)


def _worst_overlap(world, k: int, fraction: float) -> float:
    """The deepest overlap of part ``k`` (with its handles) with anything else at ``fraction`` of
    its opening; PyBullet's own self-collision is off, so this is checked on the boxes."""
    pb, cid, h = world.pb, world.cid, world.handles[k]
    n = pb.getNumJoints(h.body, physicsClientId=cid)
    mine_links = [j for j in range(n) if world.part_of(h.body, j) == k]
    q0 = pb.getJointState(h.body, h.joint, physicsClientId=cid)[0]
    pb.resetJointState(h.body, h.joint, q0 + fraction * _opening(world.joints[k]), physicsClientId=cid)
    mine = [b for j in mine_links for b in _boxes(world, h.body, j)]
    others = [b for j in [-1, *range(n)] if j not in mine_links for b in _boxes(world, h.body, j)]
    others += [b for body in world.bodies if body != h.body for b in _boxes(world, body, -1)]
    pb.resetJointState(h.body, h.joint, q0, physicsClientId=cid)

    def aabb(b):
        ext = np.abs(b[1]) @ b[2]
        return b[0] - ext, b[0] + ext

    worst = -np.inf
    for a in mine:  # only pairs whose world boxes overlap can penetrate
        alo, ahi = aabb(a)
        for b in others:
            blo, bhi = aabb(b)
            if np.all(np.minimum(ahi, bhi) - np.maximum(alo, blo) > 1e-3):
                worst = max(worst, _penetration(a, b))
    return worst


def test_every_joint_opens_clear_of_its_carcass_and_the_wrong_way_is_blocked(valset):
    out, manifest = valset
    for entry in manifest["scenes"]:
        with PyBulletWorld(load_scene(out / entry["path"])) as world:
            for k, j in enumerate(world.joints):
                for f in (0.5, 1.0):
                    assert _worst_overlap(world, k, f) < 1e-3, (j.name, f)
                if k % 4 == 0:  # the check has teeth: the same joint driven the wrong way hits its carcass
                    assert _worst_overlap(world, k, -0.5) > 2e-3, j.name


# --- physics: the project's judge opens a part pulled on its front ------------------------------
def _front_normal(world, joint) -> np.ndarray:
    """Up for a lid (its centre opens upward), else the object's front (object −y)."""
    s = np.sign(_opening(joint))
    move = s * joint.axis if joint.is_prismatic else np.cross(s * joint.axis, joint.part_centre - joint.pivot)
    if abs(unit(move)[2]) > 0.7:
        return np.array([0.0, 0.0, 1.0])
    return quat_to_matrix(world.scene.objects[joint.object_index].orientation_xyzw) @ np.array([0.0, -1.0, 0.0])


def test_parts_of_every_category_open_when_judged_and_reload_the_same(valset):
    from houseditto.pipeline.hotspots import Hotspot
    from houseditto.sim.judge import judge_hotspots
    from houseditto.sim.oracle import opening_grasps
    from houseditto.sim.sensing import observe_object

    out, manifest = valset
    tried: dict[str, int] = {}
    for entry in manifest["scenes"]:
        spec = load_scene(out / entry["path"], confine=True)
        with PyBulletWorld(spec) as world:
            for k, j in enumerate(world.joints):
                per_cat = 3 if j.category == "kitchen" else 1
                if tried.get(j.category, 0) >= per_cat or (j.category == "kitchen" and k % 7):
                    continue
                tried[j.category] = tried.get(j.category, 0) + 1
                normal = _front_normal(world, j)
                obs = observe_object(world, j.part_centre, normal)
                grasps = opening_grasps(obs, k, j, limit=3)
                assert grasps, j.name
                hot = [Hotspot(p, n, 1.0, i) for i, (p, n, _) in enumerate(grasps)]
                outcomes = judge_hotspots(world, hot)
                assert any(o.success and o.moved_part == k for o in outcomes), (j.name, outcomes)
                assert np.allclose(world.joint_positions(), 0.0)
            with PyBulletWorld(load_scene(out / entry["path"], confine=True)) as again:
                for a, b in zip(world.joints, again.joints, strict=True):
                    assert a.name == b.name and a.joint_type == b.joint_type
                    assert np.allclose(a.axis, b.axis) and np.allclose(a.pivot, b.pivot)
                    assert (a.lower, a.upper) == (b.lower, b.upper)
    assert len(tried) >= 11 and tried["kitchen"] >= 3


def test_manifest_and_layer(valset):
    out, manifest = valset
    assert json.loads((out / "manifest.json").read_text()) == manifest
    allowed = {"houseditto.conventions", "houseditto.errors", "houseditto.io_utils", "houseditto.assets.scene_spec"}
    for f in PACKAGE.glob("*.py"):
        for node in ast.walk(ast.parse(f.read_text())):
            names = ([a.name for a in node.names] if isinstance(node, ast.Import) else
                     [node.module] if isinstance(node, ast.ImportFrom) and node.module else [])
            for m in names:
                if m.startswith("houseditto") and not m.startswith("houseditto.validation_source"):
                    assert m in allowed, f"{f.name} imports {m}"
