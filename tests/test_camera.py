"""Rendering and back-projection: points land on known faces; fusion and voxels behave."""

from __future__ import annotations

import numpy as np
import pytest

from houseditto.assets.parts import FRONT_M
from houseditto.assets.scene_spec import load_scene
from houseditto.sim.camera import NOISE_MODELS, Camera, SensorNoise, capture, fuse, noise_model, voxel_downsample
from houseditto.sim.world import PyBulletWorld
from houseditto.types import PointCloud, PointTruth


def test_backprojected_front_face_is_exact(object_scene_factory):
    """A camera square in front of a drawer chest sees its drawer fronts at the known x, within 0.5 mm."""
    path = object_scene_factory("drawer_chest", 1)
    with PyBulletWorld(load_scene(path)) as world:
        j = world.joints[0]
        frame = world.pb.getLinkState(world.bodies[-1], j.link_index, physicsClientId=world.cid)[4]
        front_x = frame[0] + FRONT_M / 2  # the drawer front's outer face (link frame at the panel centre)
        cam = Camera((2.0, 0.0, j.pivot[2]), (0.0, 0.0, j.pivot[2]), 320, 240, 40.0)
        cloud = capture(world, cam)
        on_part = cloud.truth.part_index >= 0
        xs = cloud.xyz[on_part, 0]
        face = np.abs(xs - front_x) < 0.005  # handles stand proud of the face
        assert face.sum() > 1000
        assert np.max(np.abs(xs[face] - front_x)) < 5e-4
        # segmentation: every point labelled with a part is inside that part's bounding box
        for k in np.unique(cloud.truth.part_index[on_part]):
            lo, hi = world.pb.getAABB(world.bodies[-1], world.joints[k].link_index, physicsClientId=world.cid)
            pts = cloud.xyz[cloud.truth.part_index == k]
            assert np.all(pts >= np.asarray(lo) - 1e-3) and np.all(pts <= np.asarray(hi) + 1e-3)


def test_fixed_joint_handle_pixels_belong_to_the_moving_door(mesh_scene):
    with PyBulletWorld(load_scene(mesh_scene)) as world:
        assert len(world.joints) == 1  # the fixed handle joint is not a part
        body = world.bodies[0]
        assert world.part_of(body, 1) == 0  # handle link -> its movable ancestor, the door
        cloud = capture(world, Camera((1.5, -0.2, 0.5), (0.0, 0.0, 0.4), 320, 240, 60.0))
        handle = cloud.xyz[:, 0] > 0.275  # only the handle stands proud of the door face (x = 0.27)
        assert handle.sum() > 20
        assert np.all(cloud.truth.part_index[handle] == 0)


def test_voxel_downsample_keeps_one_real_point_per_voxel():
    rng = np.random.default_rng(0)
    xyz = rng.uniform(0, 0.1, (5000, 3))
    cloud = PointCloud(xyz, np.zeros_like(xyz), PointTruth(np.zeros(5000, np.int32), np.arange(5000) % 3 - 1))
    down = voxel_downsample(cloud, 0.02)
    keys = np.floor(down.xyz / 0.02).astype(int)
    assert len(np.unique(keys, axis=0)) == len(down) == 125
    idx = [int(np.flatnonzero(np.all(xyz.astype(np.float32) == p, axis=1))[0]) for p in down.xyz[:20]]
    np.testing.assert_array_equal(down.truth.part_index[:20], np.arange(5000)[idx] % 3 - 1)


def test_fusion_of_two_views_covers_more_and_noise_is_seeded(object_scene_factory):
    with PyBulletWorld(load_scene(object_scene_factory("base_cabinet", 2))) as world:
        a = capture(world, Camera((1.5, 1.0, 1.2), (0, 0, 0.4), 160, 120, 60.0))
        b = capture(world, Camera((1.5, -1.0, 1.2), (0, 0, 0.4), 160, 120, 60.0))
        fused = fuse([a, b], 0.01)
        assert len(fused) > max(len(voxel_downsample(a, 0.01)), len(voxel_downsample(b, 0.01)))
        noise = SensorNoise(depth_sigma_m=0.005, missing_fraction=0.2)
        n1 = capture(world, Camera((1.5, 1.0, 1.2), (0, 0, 0.4), 160, 120, 60.0), noise, np.random.default_rng(3))
        n2 = capture(world, Camera((1.5, 1.0, 1.2), (0, 0, 0.4), 160, 120, 60.0), noise, np.random.default_rng(3))
        np.testing.assert_array_equal(n1.xyz, n2.xyz)
        assert len(n1) == pytest.approx(0.8 * len(a), rel=0.05)


def test_named_sensor_models_do_what_their_names_say(object_scene_factory):
    """Each model of the noise study, on one view of a cabinet (about 1.9 m away): depth noise moves
    points along their rays by about its σ × range², dropping removes its fraction of the points, a
    pose error moves the whole view rigidly; "" is the exact render, an unknown name is refused."""
    cam = Camera((1.5, 1.0, 1.2), (0, 0, 0.4), 160, 120, 60.0)
    with PyBulletWorld(load_scene(object_scene_factory("base_cabinet", 2))) as world:
        exact = capture(world, cam)
        views = {name: capture(world, cam, noise_model(name), np.random.default_rng(0)) for name in NOISE_MODELS}
    assert noise_model("") is None
    with pytest.raises(ValueError, match="depth-5mm"):
        noise_model("depth-5 mm")
    rng_m = np.linalg.norm(exact.xyz - np.asarray(cam.eye), axis=1)
    for name, sigma in (("depth-2mm", 0.002), ("depth-5mm", 0.005), ("depth-10mm", 0.010)):
        moved = np.linalg.norm(views[name].xyz - exact.xyz, axis=1)
        assert len(views[name]) == len(exact)
        assert np.sqrt(np.mean((moved / np.maximum(rng_m, 0.3) ** 2) ** 2)) == pytest.approx(sigma, rel=0.1), name
    assert len(views["dropped-10pct"]) == pytest.approx(0.9 * len(exact), rel=0.02)
    shift = views["pose-1cm-1deg"].xyz - exact.xyz
    assert len(views["pose-1cm-1deg"]) == len(exact) and 1e-3 < np.linalg.norm(shift, axis=1).mean() < 0.1
    homogeneous = np.c_[exact.xyz, np.ones(len(exact))]  # one affine (here rigid) map explains every point
    fit, *_ = np.linalg.lstsq(homogeneous, views["pose-1cm-1deg"].xyz, rcond=None)
    assert np.abs(homogeneous @ fit - views["pose-1cm-1deg"].xyz).max() < 1e-4


def test_averaged_frames_shrink_depth_noise_and_leave_the_pose_error(object_scene_factory):
    """A camera at rest averaging 16 depth frames: depth noise a quarter of one frame's, a pixel missing
    only when both of two frames miss it (1% of 10%), the view's pose error exactly as in one frame."""
    cam = Camera((1.5, 1.0, 1.2), (0, 0, 0.4), 160, 120, 60.0)
    with PyBulletWorld(load_scene(object_scene_factory("base_cabinet", 2))) as world:
        exact = capture(world, cam)
        views = {(name, frames): capture(world, cam, noise_model(name), np.random.default_rng(0), frames)
                 for name in ("depth-5mm", "pose-1cm-1deg") for frames in (1, 16)}
        dropped = capture(world, cam, noise_model("dropped-10pct"), np.random.default_rng(0), 2)
    rms = {f: np.sqrt(np.mean(np.sum((views["depth-5mm", f].xyz - exact.xyz) ** 2, axis=1))) for f in (1, 16)}
    assert rms[1] / rms[16] == pytest.approx(4.0, rel=0.1)
    np.testing.assert_array_equal(views["pose-1cm-1deg", 1].xyz, views["pose-1cm-1deg", 16].xyz)
    assert len(dropped) == pytest.approx(0.99 * len(exact), rel=0.005)


def test_cloud_save_load_round_trip_and_bad_files(tmp_path):
    from houseditto.errors import InputFileError

    cloud = PointCloud(np.ones((4, 3)), np.zeros((4, 3)), PointTruth(np.zeros(4, np.int32), -np.ones(4, np.int32)),
                       {"a": 1})
    cloud.save(tmp_path / "c.npz")
    back = PointCloud.load(tmp_path / "c.npz")
    np.testing.assert_array_equal(back.xyz, cloud.xyz)
    assert back.meta == {"a": 1} and back.truth.part_index.tolist() == [-1] * 4
    (tmp_path / "bad.npz").write_text("not a zip")
    with pytest.raises(InputFileError, match=r"bad\.npz: not a readable"):
        PointCloud.load(tmp_path / "bad.npz")
    np.savez(tmp_path / "nan.npz", format_version=1, xyz=np.full((2, 3), np.nan), rgb=np.zeros((2, 3)))
    with pytest.raises(InputFileError, match="NaN"):
        PointCloud.load(tmp_path / "nan.npz")


def test_a_calibration_pose_error_repeats_at_the_same_viewpoint_and_jitter_does_not(object_scene_factory):
    """``pose-1cm-1deg`` is the camera's calibration error: looking again from the same viewpoint
    (before and after a pull) gives the same shifted cloud, another viewpoint another shift;
    ``pose-jitter-1cm-1deg`` draws a fresh error at every capture."""
    here, there = Camera((1.5, 1.0, 1.2), (0, 0, 0.4), 160, 120, 60.0), Camera((1.5, 0.9, 1.2), (0, 0, 0.4), 160, 120)
    with PyBulletWorld(load_scene(object_scene_factory("base_cabinet", 2))) as world:
        rng = np.random.default_rng(0)
        calib = noise_model("pose-1cm-1deg")
        first, again = capture(world, here, calib, rng), capture(world, here, calib, rng)
        jitter = noise_model("pose-jitter-1cm-1deg")
        j1, j2 = capture(world, here, jitter, rng), capture(world, here, jitter, rng)
        exact, elsewhere = capture(world, here), capture(world, there)
        other = capture(world, there, calib, rng)
    np.testing.assert_array_equal(first.xyz, again.xyz)
    assert np.linalg.norm(first.xyz - exact.xyz, axis=1).mean() > 1e-3  # shifted, as every time
    assert np.linalg.norm(j1.xyz - j2.xyz, axis=1).mean() > 1e-3
    shift_here = np.mean(first.xyz - exact.xyz, axis=0)
    shift_there = np.mean(other.xyz - elsewhere.xyz, axis=0)
    assert np.linalg.norm(shift_here - shift_there) > 1e-3


def test_segmentation_labels_by_table_are_the_worlds_own_lookups(object_scene_factory):
    """Every code of a render, and codes of a body and a link the world does not hold, get the object
    and part ``body_to_object`` and ``part_of`` give them."""
    from houseditto.sim.camera import render

    with PyBulletWorld(load_scene(object_scene_factory("base_cabinet", 2))) as world:
        seg = render(world, Camera((1.5, 1.0, 1.2), (0, 0, 0.4), 160, 120, 60.0))[2]
        body = world.bodies[0]
        codes = np.concatenate([np.unique(seg[seg >= 0]), [body + (40 << 24), 77]]).astype(np.int64)
        assert len(codes) > 4
        obj, part = world.labels(codes)
        want_obj = [world.body_to_object.get(int(c) & 0xFFFFFF, -1) for c in codes]
        want_part = [world.part_of(int(c) & 0xFFFFFF, (int(c) >> 24) - 1) for c in codes]
        np.testing.assert_array_equal(obj, want_obj)
        np.testing.assert_array_equal(part, want_part)
        assert set(part[:-2]) >= {-1, 0} and obj[-1] == -1 and part[-2] == -1  # static, a part, none
        np.testing.assert_array_equal(world.labels(codes[:-2])[1], part[:-2])  # the tables alone
