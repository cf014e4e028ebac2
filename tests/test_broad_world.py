"""The broad training world: domain randomisation, showrooms and colour-free augmentation."""

from __future__ import annotations

import numpy as np
import pytest

from houseditto.assets.apartment import _overlap
from houseditto.assets.furniture import build
from houseditto.assets.parts import HANDLE_STYLES
from houseditto.assets.randomise import Randomisation, draw_style, repaint, reweigh, stretch
from houseditto.assets.showroom import modular_cabinet, showroom, write_broad_scene, write_world_scene
from houseditto.data.datasets import colour_free


def _files(folder):
    return {p.relative_to(folder).as_posix(): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def test_a_broad_scene_is_a_function_of_its_seed(tmp_path):
    a, b = write_broad_scene(3, tmp_path / "a").parent, write_broad_scene(3, tmp_path / "b").parent
    strip = [(k, v.replace(str(a).encode(), b"").replace(str(b).encode(), b"")) for k, v in _files(a).items()]
    assert strip == [(k, v.replace(str(b).encode(), b"")) for k, v in _files(b).items()]
    with pytest.raises(ValueError, match="unknown world"):
        write_world_scene("moon", 0, tmp_path / "c")


def test_showrooms_stand_free_without_a_floor_plan_at_any_yaw_and_do_not_overlap():
    yaws, kinds = [], set()
    for seed in range(8):
        placed, structure = showroom(seed)
        assert [b.size[2] for b in structure.links[0].boxes] == [0.1]  # a floor slab, no walls
        floor_objects = [p for p in placed if p.position[2] == 0.0]
        for i, p in enumerate(floor_objects):
            for q in floor_objects[i + 1:]:
                assert not _overlap(p.lo, p.hi, q.lo, q.hi, 0.005), (seed, p.model.name, q.model.name)
        for p in placed:
            if p.position[2] > 0:  # stands on something: its footprint lies over another object's
                assert any(np.all(p.lo[:2] >= q.lo[:2] - 0.05) and np.all(p.hi[:2] <= q.hi[:2] + 0.05)
                           for q in placed if q is not p), (seed, p.model.name)
        yaws += [p.yaw for p in placed]
        kinds |= {p.model.category for p in placed}
    assert np.ptp(np.mod(yaws, np.pi / 2)) > 0.5  # not only the four wall-aligned yaws
    assert {"modular_cabinet", "clutter"} <= kinds


def test_a_showroom_scene_loads_its_parts_closed_and_declares_no_rooms(tmp_path):
    from houseditto.assets.scene_spec import load_scene
    from houseditto.sim.world import PyBulletWorld

    seed = next(s for s in range(20) if write_broad_scene(s, tmp_path / str(s)) and
                load_scene(tmp_path / str(s)).meta.get("kind") == "showroom")
    spec = load_scene(tmp_path / str(seed))
    assert "rooms" not in spec.meta
    with PyBulletWorld(spec) as world:
        assert len(world.joints) >= 1
        world.step(120)
        assert np.allclose(world.joint_positions(), 0.0, atol=1e-3)


def test_a_modular_cabinet_hinges_side_doors_on_its_outer_sides_only():
    for seed in range(30):
        model = modular_cabinet(np.random.default_rng(seed), "m", draw_style(np.random.default_rng(seed)))
        lo, hi = model.bounds()
        assert 0.29 < hi[1] - lo[1] < 2.5 and 0.29 < hi[2] - lo[2] < 2.6
        for j in model.joints:
            if j.joint_type == "revolute" and abs(j.axis[2]) == 1.0:  # a side-hinged door
                assert min(abs(j.origin[1] - lo[1]), abs(j.origin[1] - hi[1])) < 0.03, (seed, j.name)


def test_randomisation_draws_gaps_handles_proportions_masses_and_looks():
    rng = np.random.default_rng(0)
    cfg = Randomisation()
    style = draw_style(rng, cfg)
    assert cfg.gap_m[0] <= style.gap_m <= cfg.gap_m[1] and style.handle_styles == HANDLE_STYLES
    assert abs(sum(style.handle_p) - 1.0) < 1e-9
    model = build("drawer_chest", 4, style=style)
    travel = [j.upper for j in model.joints]
    stretch(model, (2.0, 1.0, 1.0))
    assert np.allclose([j.upper for j in model.joints], 2.0 * np.array(travel))  # drawers slide along x
    reweigh(model, rng, cfg)
    movable = {j.child for j in model.joints}
    assert all(lk.mass_kg >= cfg.min_mass_kg for lk in model.links if lk.name in movable)
    assert all(cfg.damping[0] <= j.damping <= cfg.damping[1] for j in model.joints)
    assert f'damping="{model.joints[0].damping:.6g}"' in model.to_urdf()
    looks = set()
    for seed in range(40):
        m = build("base_cabinet", seed)
        look = repaint(m, np.random.default_rng(seed), cfg)
        looks.add(look)
        if look == "grey":
            rgb = np.array([b.rgba[:3] for lk in m.links for b in lk.boxes])
            assert np.ptp(rgb.mean(axis=1)) < 0.2 and np.abs(rgb - rgb.mean(axis=1, keepdims=True)).max() < 0.15
    assert looks == {"palette", "grey", "mono", "per_link", "per_box"}


def test_colour_free_keeps_brightness_and_drops_hue():
    rgb = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.5, 0.5, 0.5]], np.float32)
    grey = colour_free(rgb, np.random.default_rng(0))
    assert np.allclose(grey[:, 0], grey[:, 1]) and np.allclose(grey[:, 1], grey[:, 2])
    assert grey[0, 0] > grey[1, 0] and grey.min() >= 0.0 and grey.max() <= 1.0
