"""Scene scans and object observations."""

from __future__ import annotations

import numpy as np

from houseditto.assets.scene_spec import load_scene
from houseditto.sim.sensing import (
    ObserveConfig,
    ScanConfig,
    close_viewpoints,
    observe_object,
    scan_scene,
    scan_viewpoints,
)
from houseditto.sim.world import PyBulletWorld


def test_room_scan_sees_every_part_with_few_renders(one_room_apartment):
    with PyBulletWorld(load_scene(one_room_apartment)) as world:
        cfg = ScanConfig(width=320, height=240)
        cams = scan_viewpoints(world, cfg)
        room = world.scene.meta["rooms"][0]
        area = (room["x1"] - room["x0"]) * (room["y1"] - room["y0"])
        assert len(cams) <= 6 * np.ceil(area / 4.0 + 1)  # ~one eye per 4 m², six yaws each
        scan = scan_scene(world, cfg)
        seen = np.bincount(scan.truth.part_index[scan.truth.part_index >= 0], minlength=len(world.joints))
        assert np.all(seen > 20), [j.name for j, n in zip(world.joints, seen) if n <= 20]
        keys = np.floor(scan.xyz / cfg.voxel_m).astype(np.int64)
        assert len(np.unique(keys, axis=0)) == len(scan)  # one point per 1.5 cm voxel
        assert scan.meta["renders"] == len(cams)


def test_object_observation_is_cropped_and_centred(object_scene_factory):
    with PyBulletWorld(load_scene(object_scene_factory("refrigerator", 1))) as world:
        j = world.joints[0]
        cfg = ObserveConfig(crop_m=0.5)
        obs = observe_object(world, j.part_centre, [1, 0, 0], cfg)
        assert len(obs.camera_eyes) == 3
        np.testing.assert_allclose(np.linalg.norm(obs.camera_eyes - j.part_centre, axis=1), cfg.distance_m)
        assert np.all(np.abs(obs.cloud.xyz - j.part_centre) <= 0.5 + 1e-6)
        assert (obs.cloud.truth.part_index == 0).mean() > 0.3


def test_close_eyes_stand_clear_of_what_the_survey_saw():
    """A survey of two 0.6 m cabinets 4 m apart on a floor, with a scatter of stray points: the close
    eyes stand on the grid at eye height above the floor, clear of both cabinets, the strays block
    no eye, and a survey of bare floor gives none."""
    rng = np.random.default_rng(0)
    floor = np.c_[rng.uniform(-4, 4, (20000, 2)), rng.normal(0.0, 0.01, 20000)]
    boxes = [rng.uniform([x - 0.3, -0.3, 0.0], [x + 0.3, 0.3, 0.9], (3000, 3)) for x in (-2.0, 2.0)]
    strays = rng.uniform([-3, -3, 0.2], [3, 3, 1.8], (200, 3))  # under one per obstacle column
    cfg = ScanConfig(stride_m=1.0)
    cams = close_viewpoints(np.vstack([floor, *boxes, strays]), cfg)
    eyes = np.unique([c.eye for c in cams], axis=0)
    assert len(cams) == cfg.yaws * len(eyes) and len(eyes) >= 15  # 21 grid eyes, the cabinets block a few
    np.testing.assert_allclose(eyes[:, 2], cfg.height_m, atol=0.06)
    for x in (-2.0, 2.0):
        gap = np.linalg.norm(np.maximum(np.abs(eyes[:, :2] - [x, 0.0]) - 0.3, 0.0), axis=1)
        assert gap.min() >= cfg.close_clearance_m - cfg.obstacle_cell_m
    assert close_viewpoints(floor, cfg) == []


def test_a_noisy_scene_without_rooms_is_scanned_close_and_its_noise_shrinks(tmp_path):
    """Three free-standing objects on a floor slab (a validation-source scene): exact renders leave the
    survey smooth and the ring is the scan; under a depth camera's noise (σ 5 mm at 1 m, growing with
    range²) the survey is rough, the close views follow, every movable part is seen, and the fused scan
    lies nearer the exact surfaces than the ring's alone."""
    from scipy.spatial import cKDTree

    from houseditto.geometry import roughness
    from houseditto.sim.camera import capture, fuse, noise_model
    from houseditto.sim.sensing import TRAINING_SCAN
    from houseditto.validation_source import write_scene

    write_scene(["cabinet", "chest", "refrigerator"], tmp_path, 7, "s")
    with PyBulletWorld(load_scene(tmp_path / "scene.json")) as world:
        ring = scan_viewpoints(world, TRAINING_SCAN)
        exact = scan_scene(world, TRAINING_SCAN)
        noisy = scan_scene(world, TRAINING_SCAN, noise_model("depth-5mm"), seed=1)
        rng = np.random.default_rng(1)
        ring_only = fuse([capture(world, c, noise_model("depth-5mm"), rng, TRAINING_SCAN.frames) for c in ring],
                         TRAINING_SCAN.voxel_m)
        n_parts = len(world.joints)
    assert roughness(exact.xyz) < TRAINING_SCAN.close_roughness_m < roughness(ring_only.xyz)
    assert exact.meta["renders"] == len(ring) == len(exact.meta["viewpoints"])
    assert noisy.meta["renders"] > len(ring) and len(noisy.meta["viewpoints"]) == noisy.meta["renders"]
    seen = np.bincount(noisy.truth.part_index[noisy.truth.part_index >= 0], minlength=n_parts)
    assert np.all(seen > 20), seen
    surface = cKDTree(exact.xyz)
    error = {name: np.median(surface.query(c.xyz)[0]) for name, c in (("close", noisy), ("ring", ring_only))}
    assert error["close"] < 0.7 * error["ring"], error


def test_fusion_keeps_each_surface_as_its_nearest_eye_saw_it():
    """A 1 m square seen from 1 m (σ 2 mm along the rays) and from 4 m (σ 3 cm), and a face beside
    it only the far eye sees: fused nearest first, the square is the near view's (every point within
    1 cm of it: the far views' points that erred past ``fill_m`` are strays, dropped;
    first-point-per-voxel fusion of the same views leaves most of them farther) and the far-only face
    is kept whole."""
    from houseditto.sim.camera import fuse, voxel_downsample
    from houseditto.sim.sensing import fuse_nearest_first
    from houseditto.types import PointCloud

    rng = np.random.default_rng(0)
    g = np.arange(-0.5, 0.5, 0.005)
    square = np.c_[np.stack(np.meshgrid(g, g), -1).reshape(-1, 2), np.zeros(len(g) ** 2)]
    side = square[(square[:, 0] < -0.3)] * [0.5, 1, 0] + [2.0, 0, 0]  # a 0.1 x 1 m face at x = 2

    def view(points, eye, sigma):
        ray = points - eye
        ray /= np.linalg.norm(ray, axis=1, keepdims=True)
        xyz = points + ray * rng.normal(0.0, sigma, (len(points), 1))
        return PointCloud(xyz, np.zeros_like(xyz))

    near_eye, far_eye = np.array([0.0, 0.0, 1.0]), np.array([0.5, 0.0, 4.0])
    views = [view(square, far_eye, 0.03), view(np.vstack([square, side]), far_eye, 0.03),
             view(square, near_eye, 0.002)]
    cfg = ScanConfig(voxel_m=0.025)
    fused = fuse_nearest_first(views, [far_eye, far_eye, near_eye], cfg)
    plain = fuse(views, cfg.voxel_m)
    on_square = lambda c: c.xyz[c.xyz[:, 0] < 1.0]  # noqa: E731
    assert np.abs(on_square(fused)[:, 2]).max() < 0.01
    assert np.mean(np.abs(on_square(plain)[:, 2]) > 0.01) > 0.5
    far_only = fused.xyz[fused.xyz[:, 0] > 1.5]
    assert len(far_only) >= 0.9 * len(voxel_downsample(PointCloud(side, np.zeros_like(side)), cfg.voxel_m))
    keys = np.floor(fused.xyz / cfg.voxel_m).astype(np.int64)
    assert len(np.unique(keys, axis=0)) == len(fused)
