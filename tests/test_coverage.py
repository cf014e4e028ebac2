"""The coverage phase: planar regions proposed from the scan alone, tried when the map says nothing."""

from __future__ import annotations

import numpy as np
import pytest

from houseditto.pipeline.loop.coverage import CoverageConfig, coverage_tiles, planar_regions


def _box_faces(step=0.01):
    """A 0.6 m cube standing on a 3 m floor: five visible faces as 1 cm grids, with their normals."""
    g = np.arange(step / 2, 0.6, step)
    u, v = (a.ravel() for a in np.meshgrid(g, g))
    zero, one = np.zeros_like(u), np.full_like(u, 0.6)
    faces = [(np.stack([one, u, v], 1), [1, 0, 0]), (np.stack([zero, u, v], 1), [-1, 0, 0]),
             (np.stack([u, one, v], 1), [0, 1, 0]), (np.stack([u, zero, v], 1), [0, -1, 0]),
             (np.stack([u, v, one], 1), [0, 0, 1])]
    f = np.arange(-1.2, 1.8, step)
    fx, fy = (a.ravel() for a in np.meshgrid(f, f))
    floor = np.stack([fx, fy, np.zeros_like(fx)], 1)
    floor = floor[~((floor[:, 0] > 0) & (floor[:, 0] < 0.6) & (floor[:, 1] > 0) & (floor[:, 1] < 0.6))]
    xyz = np.concatenate([p for p, _ in faces] + [floor])
    normals = np.concatenate([np.tile(n, (len(p), 1)) for p, n in faces] + [np.tile([0, 0, 1], (len(floor), 1))])
    return xyz.astype(np.float64), normals.astype(np.float64)


def test_planar_regions_split_a_box_into_its_faces():
    from houseditto.geometry import estimate_normals

    xyz, _ = _box_faces()
    eyes = np.array([[1.2, 0.3, 0.3], [-0.6, 0.3, 0.3], [0.3, 1.2, 0.3], [0.3, -0.6, 0.3], [0.3, 0.3, 1.2]])
    normals, curvature = estimate_normals(xyz, eyes, with_curvature=True)
    labels = planar_regions(xyz, normals, CoverageConfig(), curvature)
    # away from the creases, each 60 × 60 face grid is one region, and the floor another
    inner = np.all((xyz > 0.05) & (xyz < 0.55) | (np.abs(xyz - 0.6) < 1e-6) | (np.abs(xyz) < 1e-6), axis=1)
    faces = [np.unique(labels[lo:lo + 3600][inner[lo:lo + 3600]]) for lo in range(0, 5 * 3600, 3600)]
    assert all(len(f) == 1 for f in faces)
    floor = labels[5 * 3600:][np.linalg.norm(xyz[5 * 3600:, :2] - 0.3, axis=1) > 0.6]
    assert len({f[0] for f in faces} | {int(np.bincount(floor).argmax())}) == 6
    assert not np.isin(floor, [f[0] for f in faces]).any()


def test_tiles_cover_the_fronts_not_the_floor_and_face_out():
    xyz, _ = _box_faces()
    eyes = np.array([[1.2, 0.3, 0.3], [-0.6, 0.3, 0.3], [0.3, 1.2, 0.3], [0.3, -0.6, 0.3], [0.3, 0.3, 1.2]])
    tiles = coverage_tiles(xyz.astype(np.float32), np.zeros(len(xyz)), eyes, CoverageConfig(tile_m=0.4))
    # four 0.6 m sides cut into 2 × 2 tiles, the top into 2 × 2; the 3 m floor is too large
    assert len(tiles) == 20
    assert all(t.centre[2] > 0.05 for t in tiles)
    sides = [t for t in tiles if abs(t.grasps[0].normal[2]) < 0.1]
    assert len(sides) == 16
    for t in sides:  # every grasp faces out of its face, away from the box's centre
        assert np.dot(t.grasps[0].normal, t.centre - np.array([0.3, 0.3, 0.3])) > 0
        assert 2 <= len(t.grasps) <= 4


@pytest.fixture(scope="module")
def cabinet(object_scene_factory):
    from houseditto.assets.scene_spec import load_scene
    from houseditto.pipeline.system import SystemConfig
    from houseditto.sim.robot import SimRobot

    cfg = SystemConfig()
    robot = SimRobot(load_scene(object_scene_factory("base_cabinet", 0)), cfg.scan, cfg.observe)
    yield robot, robot.scan(), cfg
    robot.close()


def test_a_map_that_scores_everything_low_still_finds_the_cabinets_parts(cabinet):
    """No hotspot at all (the map scored every point 0): the coverage phase alone opens the parts."""
    from houseditto.eval.scene_match import evaluate_scene
    from houseditto.pipeline.loop import StopReason, explore_hotspots
    from houseditto.pipeline.system import load_estimator, scene_tiles

    robot, scan, cfg = cabinet
    tiles = scene_tiles(scan, np.zeros(len(scan)), cfg)
    parts, log = explore_hotspots(robot, [], load_estimator(cfg), cfg.explore, tiles=tiles)
    ev = evaluate_scene(parts, scan.xyz, scan.truth)
    assert ev["true_parts"] == len(ev["found"]) == 3, (ev["found"], log.to_dict())
    assert all(r["axis_deg"] < 3.0 for r in ev["rows"])
    assert log.coverage_tried == log.tried and log.stop_reason == StopReason.COVERED
    assert log.coverage_tried <= cfg.explore.coverage.tries_per_tile * len(tiles)
