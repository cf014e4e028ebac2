"""A user's scan frame: millimetres and a tilted, offset floor levelled to the world frame, and back."""

from __future__ import annotations

import numpy as np
import pytest

from houseditto.scan_io import from_z_up, load_levelled_scan, to_z_up, write_ply
from houseditto.scan_io.frame import InputFrame, LevelConfig, level_frame


def _room(rng) -> np.ndarray:
    """A 4 m × 4 m floor and a 0.8 m cabinet-sized box on it (metres, z up, floor at z = 0)."""
    floor = np.c_[rng.uniform(-2, 2, (6000, 2)), np.zeros(6000)]
    box = rng.uniform([-0.3, -0.3, 0.0], [0.3, 0.3, 0.8], (3000, 3))
    return np.concatenate([floor, box])


def _tilt(deg: float) -> np.ndarray:
    a = np.deg2rad(deg)
    return np.array([[1.0, 0.0, 0.0], [0.0, np.cos(a), -np.sin(a)], [0.0, np.sin(a), np.cos(a)]])


def test_a_tilted_offset_millimetre_scan_is_levelled_and_maps_back(tmp_path):
    rng = np.random.default_rng(0)
    world = _room(rng)
    sensor_z_up = (world @ _tilt(4.0).T + [0.5, -1.0, 1.3]) * 1000.0  # the sensor's frame, in mm
    sensor = from_z_up(sensor_z_up, "y")  # ... stored y-up
    write_ply(tmp_path / "scan.ply", sensor.astype(np.float32))
    scan, frame = load_levelled_scan(tmp_path / "scan.ply", "y")
    assert frame.floor_found and frame.scale == pytest.approx(1e-3)
    floor = scan.xyz[:6000]
    assert np.abs(floor[:, 2]).max() < 0.005  # the floor at z = 0 within 5 mm everywhere
    top = scan.xyz[6000:, 2].max()
    assert top == pytest.approx(0.8, abs=0.01)
    back = frame.to_input(scan.xyz.astype(np.float64))
    assert np.abs(back - sensor).max() < 0.5  # round trip within half a millimetre (float32 storage)
    up_in_input = frame.direction_to_input(np.array([0.0, 0.0, 1.0]))[0]
    assert np.rad2deg(np.arccos(up_in_input @ from_z_up(_tilt(4.0)[:, 2][None], "y")[0])) < 0.2
    m = frame.matrix()
    assert np.allclose((np.c_[sensor, np.ones(len(sensor))] @ m.T)[:, :3], frame.to_world(to_z_up(sensor, "y")))


def test_no_floor_fixes_only_the_units_and_a_level_scan_stays_put():
    rng = np.random.default_rng(1)
    wall = np.c_[np.zeros(3000), rng.uniform(-2, 2, (3000, 2))]
    frame = level_frame(wall, "z", LevelConfig())
    assert not frame.floor_found and frame.scale == 1.0 and frame == InputFrame("z", 1.0)
    level = level_frame(_room(rng), "z")
    assert level.floor_found and np.allclose(level.rotation, np.eye(3), atol=1e-3)
    assert abs(level.translation[2]) < 1e-3


def test_a_real_style_scan_gives_the_map_and_hotspots_of_its_clean_twin(tmp_path, object_scene_factory):
    """A simulated cabinet scan written as a user's sensor would (tilted 3°, offset, millimetres, y up,
    NaN rows; a big-endian PLY and a binary_compressed PCD) maps back onto the clean z-up scan within
    half a millimetre, and its affordance map and hotspots are the clean scan's up to the map's own
    sampling noise (the clean scan mapped with another sampling seed): a millimetre moves some points
    across the map's voxels, and the points each block samples change with them."""
    from dataclasses import replace

    from scipy.spatial import cKDTree

    from houseditto.assets.scene_spec import load_scene
    from houseditto.pipeline.affordance_map import predict_affordance
    from houseditto.pipeline.hotspots import find_hotspots
    from houseditto.pipeline.system import SystemConfig, load_affordance
    from houseditto.sim.robot import SimRobot
    from scan_fixtures import packed_rgb, pcd_bytes, ply_bytes, vertex_element

    cfg = SystemConfig()
    with SimRobot(load_scene(object_scene_factory("base_cabinet", 0)), cfg.scan, cfg.observe) as robot:
        clean = robot.scan()
    model = load_affordance(cfg.affordance_weights)

    def mapped(scan, seed=0):
        scores = predict_affordance(model, scan, replace(cfg.block, seed=seed))
        eyes = np.asarray([[*scan.xyz[:, :2].mean(axis=0), 1.2]])
        return scores, np.array([h.point for h in find_hotspots(scan.xyz, scores, eyes, cfg.explore.nms)])

    def near(a, b) -> float:
        """Fraction of the hotspots ``b`` within 3 cm of one of ``a``."""
        return float(np.mean(cKDTree(a).query(b)[0] < 0.03))

    want_scores, want = mapped(clean)
    noise_scores, noise = mapped(clean, seed=1)
    noise_diff, noise_near = np.abs(noise_scores - want_scores).mean(), near(want, noise)
    tilt, offset = _tilt(3.0), np.array([0.5, -1.0, 1.3])
    sensor = from_z_up((clean.xyz.astype(np.float64) @ tilt.T + offset) * 1000.0, "y")
    xyz = np.concatenate([sensor[:500], np.full((40, 3), np.nan), sensor[500:]])
    rgb = np.round(np.concatenate([clean.rgb[:500], np.zeros((40, 3)), clean.rgb[500:]]) * 255).astype(np.uint8)
    (tmp_path / "scan.ply").write_bytes(ply_bytes([vertex_element(xyz, rgb, "double")], "binary_big_endian"))
    (tmp_path / "scan.pcd").write_bytes(pcd_bytes([("x", "F", 4, xyz[:, 0]), ("y", "F", 4, xyz[:, 1]),
                                                   ("z", "F", 4, xyz[:, 2]), ("rgb", "F", 4, packed_rgb(rgb))],
                                                  "binary_compressed"))
    for name in ("scan.ply", "scan.pcd"):
        scan, frame = load_levelled_scan(tmp_path / name, "y")
        assert len(scan) == len(clean) and frame.floor_found and frame.scale == pytest.approx(1e-3)

        def to_world(p, frame=frame):
            return (to_z_up(frame.to_input(p), "y") / 1000.0 - offset) @ tilt  # the sensor's frame → world

        assert np.abs(to_world(scan.xyz) - clean.xyz).max() < 5e-4
        scores, got = mapped(scan)
        assert np.abs(scores - want_scores).mean() <= 1.5 * noise_diff, name
        assert abs(len(got) - len(want)) <= max(3, 2 * abs(len(noise) - len(want))), name
        assert near(want, to_world(got)) >= noise_near - 0.1, name
