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
