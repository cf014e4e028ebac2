"""Scene model, URDF export, PCD reading and the interaction loop's small pieces, on hand-made cases."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest

from houseditto.errors import InputFileError
from houseditto.export.urdf import oriented_box, scene_urdf, voxel_surface_obj, write_scene_urdf
from houseditto.pipeline.loop.config import ExploreConfig
from houseditto.pipeline.loop.queue import spread_order
from houseditto.pipeline.loop.rounds import orient_opening
from houseditto.pipeline.loop.trial import cloud_changed
from houseditto.pipeline.scene_model import DiscoveredPart, InteractionRecord, SceneModel, group_objects, near_segments
from houseditto.types import JointEstimate


def _plate(centre, size=(0.02, 0.4, 0.6), n=2000, seed=0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return (np.asarray(centre) + (rng.random((n, 3)) - 0.5) * np.asarray(size)).astype(np.float32)


def _part(i, centre, joint_type="revolute", axis=(0, 0, 1), pivot=None) -> DiscoveredPart:
    seg = _plate(centre, seed=i)
    pivot = np.asarray(centre, float) + np.array([0, -0.2, 0]) if pivot is None else np.asarray(pivot, float)
    return DiscoveredPart(i, joint_type, np.asarray(axis, float), pivot, (0.0, 0.5), seg, seg, 0.5, "geometry")


def test_group_objects_by_segment_gap():
    parts = [_part(0, (0, 0, 0.5)), _part(1, (0, 0.42, 0.5)), _part(2, (0, 3.0, 0.5))]
    group_objects(parts, gap_m=0.05)
    assert [p.object_id for p in parts] == [0, 0, 1]


def test_near_segments():
    parts = [_part(0, (0, 0, 0.5))]
    near = near_segments(np.array([[0.0, 0.0, 0.5], [0.0, 0.0, 2.0]]), parts, 0.04)
    assert near.tolist() == [True, False]


def test_scene_model_roundtrip_and_bad_files(tmp_path):
    model = SceneModel([_part(0, (0, 0, 0.5)), _part(1, (1, 0, 0.5), "prismatic", (1, 0, 0))],
                       _plate((0, 0, 0), (3, 3, 0.01)), np.full((2000, 3), 0.5, np.float32), "test", {"k": 1})
    model.save(tmp_path)
    back = SceneModel.load(tmp_path / "articulation.json")
    assert [p.joint_type for p in back.parts] == ["revolute", "prismatic"]
    assert np.allclose(back.parts[1].axis, [1, 0, 0]) and np.allclose(back.parts[0].segment_xyz,
                                                                       model.parts[0].segment_xyz)
    doc = json.loads((tmp_path / "articulation.json").read_text())
    doc["format_version"] = 9
    (tmp_path / "articulation.json").write_text(json.dumps(doc))
    with pytest.raises(InputFileError, match="format_version 9"):
        SceneModel.load(tmp_path)
    (tmp_path / "articulation.json").write_text("{")
    with pytest.raises(InputFileError, match="not valid JSON"):
        SceneModel.load(tmp_path)


def test_interaction_records_keep_the_arcs_tilt_and_read_the_older_flag():
    c = np.array([0.1, 0.2, 0.3])
    rec = InteractionRecord(c, c, c, c, c, 0.5, "revolute", np.array([0.0, 0.0, 1.0]), c, "geometry", 0.8123456789)
    back = InteractionRecord.from_dict(json.loads(json.dumps(rec.to_dict())))
    assert back.swept_arc and back.arc_tilt_deg == 0.812346
    plain = InteractionRecord.from_dict(json.loads(json.dumps(replace(rec, arc_tilt_deg=None).to_dict())))
    assert not plain.swept_arc
    older = {k: v for k, v in rec.to_dict().items() if k != "arc_tilt_deg"}
    assert InteractionRecord.from_dict({**older, "swept_arc": True}).arc_tilt_deg == 90.0  # a hinge, no axis pinned
    assert not InteractionRecord.from_dict({**older, "swept_arc": False}).swept_arc


def test_oriented_box_of_a_rotated_plate():
    from scipy.spatial.transform import Rotation

    rot = Rotation.from_euler("z", 30, degrees=True).as_matrix()
    pts = _plate((0, 0, 0), (0.02, 0.4, 0.6), 5000) @ rot.T + [1.0, 2.0, 0.5]
    centre, r, size = oriented_box(pts)
    assert np.allclose(centre, [1.0, 2.0, 0.5], atol=0.01)
    assert np.allclose(np.sort(size), [0.019, 0.384, 0.576], atol=0.012)  # 2nd–98th percentiles
    thin = r[:, np.argmin(size)]
    assert abs(abs(thin @ (rot @ [1.0, 0.0, 0.0])) - 1.0) < 1e-3


def test_voxel_surface_obj_counts_exposed_faces():
    one = voxel_surface_obj(np.array([[0.01, 0.01, 0.01]]), 0.05)
    assert one.count("\nf ") == 6 and one.count("\nv ") == 8
    two = voxel_surface_obj(np.array([[0.01, 0.01, 0.01], [0.06, 0.01, 0.01]]), 0.05)
    assert two.count("\nf ") == 10 and two.count("\nv ") == 12


def test_urdf_loads_with_joint_types_limits_and_axes(tmp_path):
    import pybullet as pb

    from houseditto.conventions import quat_to_matrix

    model = SceneModel([_part(0, (0, 0, 0.5)), _part(1, (1, 0, 0.5), "prismatic", (1, 0, 0))],
                       _plate((0, 0, 0), (3, 3, 0.01)), np.full((2000, 3), 0.5, np.float32), "test")
    path = write_scene_urdf(model, tmp_path)
    assert "<mesh filename=\"static.obj\"/>" in scene_urdf(model)
    cid = pb.connect(pb.DIRECT)
    try:
        body = pb.loadURDF(str(path), useFixedBase=True, physicsClientId=cid)
        n = pb.getNumJoints(body, physicsClientId=cid)
        infos = [pb.getJointInfo(body, j, physicsClientId=cid) for j in range(n)]
        assert [i[2] for i in infos] == [pb.JOINT_REVOLUTE, pb.JOINT_PRISMATIC]
        assert [round(i[9], 4) for i in infos] == [0.5, 0.5]
        # pybullet reports a joint axis in the child's inertial frame (rotated to the box's principal axes)
        inertial_rot = quat_to_matrix(pb.getDynamicsInfo(body, 1, physicsClientId=cid)[4])
        assert np.allclose(inertial_rot @ np.asarray(infos[1][13]), [1, 0, 0], atol=1e-6)
        pb.resetJointState(body, 1, 0.3, physicsClientId=cid)
        moved = pb.getLinkState(body, 1, computeForwardKinematics=True, physicsClientId=cid)[4]
        assert np.allclose(moved, np.asarray(model.parts[1].pivot) + np.array([0.3, 0, 0]), atol=1e-5)
    finally:
        pb.disconnect(cid)


def test_read_pcd_ascii_and_binary_with_packed_colour(tmp_path):
    from houseditto.scan_io import read_cloud_file

    xyz = np.array([[0.1, 0.2, 0.3], [1.0, -1.0, 2.0]], np.float32)
    packed = np.array([(255 << 16) | (128 << 8) | 0, (0 << 16) | (0 << 8) | 255], np.uint32)
    head = ("VERSION .7\nFIELDS x y z rgb\nSIZE 4 4 4 4\nTYPE F F F F\nCOUNT 1 1 1 1\nWIDTH 2\nHEIGHT 1\n"
            "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 2\n")
    rgb_f = packed.view(np.float32)
    rows = "".join(f"{x:.6f} {y:.6f} {z:.6f} {c!r}\n" for (x, y, z), c in zip(xyz.tolist(), rgb_f.tolist()))
    (tmp_path / "a.pcd").write_text(head + "DATA ascii\n" + rows)
    arr = np.zeros(2, np.dtype([("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("rgb", "<f4")]))
    arr["x"], arr["y"], arr["z"], arr["rgb"] = xyz[:, 0], xyz[:, 1], xyz[:, 2], rgb_f
    (tmp_path / "b.pcd").write_bytes((head + "DATA binary\n").encode() + arr.tobytes())
    for name in ("a.pcd", "b.pcd"):
        c = read_cloud_file(tmp_path / name)
        assert np.allclose(c.xyz, xyz, atol=1e-6), name
        assert np.allclose(c.rgb, [[1.0, 128 / 255, 0.0], [0.0, 0.0, 1.0]], atol=1e-6), name
    (tmp_path / "c.pcd").write_text(head + "DATA binary_compressed\n")  # the header, no data
    with pytest.raises(InputFileError, match=r"c\.pcd: truncated"):
        read_cloud_file(tmp_path / "c.pcd")
    (tmp_path / "d.pcd").write_text(head + "DATA lzma\n")
    with pytest.raises(InputFileError, match=r"d\.pcd: .*DATA"):
        read_cloud_file(tmp_path / "d.pcd")


def test_orient_opening_makes_the_observed_motion_positive():
    mask = np.zeros(3, bool)
    est = JointEstimate("revolute", np.array([0.0, 0.0, 1.0]), np.zeros(3), 0.4, mask, mask, "network", 1.0)
    # contact at +x from the hinge moving towards −y: a clockwise (negative about +z) turn
    flipped = orient_opening(est, [0.5, 0.0, 0.0], [0.45, -0.2, 0.0])
    assert np.allclose(flipped.axis, [0, 0, -1]) and flipped.state == 0.4
    pri = JointEstimate("prismatic", np.array([1.0, 0.0, 0.0]), np.zeros(3), 0.3, mask, mask, "network", 1.0)
    assert np.allclose(orient_opening(pri, [0, 0, 0], [-0.3, 0, 0]).axis, [-1, 0, 0])


def test_cloud_changed_needs_enough_moved_points():
    before = _plate((0, 0, 0.5), n=3000)
    assert not cloud_changed(before, before + 0.001, ExploreConfig())
    after = before.copy()
    after[:200] += [0.2, 0.0, 0.0]
    assert cloud_changed(before, after, ExploreConfig())


def test_tall_door_seen_in_two_crops_merges_but_stacked_doors_and_drawers_do_not():
    from houseditto.pipeline.loop.partbook import find_same_part

    def front(z0, z1, seed, joint="revolute"):
        """A front's segment as the observations give it: the 1 cm voxel grid, centroids jittered by 1 mm."""
        rng = np.random.default_rng(seed)
        y, z = np.meshgrid(np.arange(0.005, 0.5, 0.01), np.arange(z0 + 0.005, z1, 0.01))
        pts = np.stack([np.zeros(y.size), y.ravel(), z.ravel()], 1) + rng.normal(0, 0.001, (y.size, 3))
        axis = np.array([0.0, 0.0, 1.0]) if joint == "revolute" else np.array([1.0, 0.0, 0.0])
        return DiscoveredPart(seed, joint, axis, np.array([0.0, 0.0, (z0 + z1) / 2]),
                              (0.0, 1.0), pts.astype(np.float32), pts.astype(np.float32), 1.0, "geometry")

    cfg = ExploreConfig()
    low, high = front(0.0, 1.2, 0), front(1.0, 2.0, 1)  # one 2 m door, two crops sharing 0.2 m
    assert find_same_part(high, [low], cfg) == 0
    lower, upper = front(0.0, 1.0, 2), front(1.01, 2.0, 3)  # two doors on one hinge line, 1 cm apart
    assert find_same_part(upper, [lower], cfg) is None
    other_hinge = front(1.0, 2.0, 4)
    other_hinge.pivot = np.array([0.0, 0.5, 1.5])  # the same surface band, but hinged on the other side
    assert find_same_part(other_hinge, [low], cfg) is None  # 20% overlap is not enough without the same joint
    # stacked drawers (fronts 3 mm apart, each segment bleeding a row onto the other) stay two parts;
    # the same drawer explored twice is one
    drawer, above = front(0.0, 0.2, 5, "prismatic"), front(0.193, 0.4, 6, "prismatic")
    assert find_same_part(above, [drawer], cfg) is None
    assert find_same_part(front(0.0, 0.2, 7, "prismatic"), [above, drawer], cfg) == 1
    # the same ~15% overlap merges when one joint never passed a fit (a poor first look at a part)
    fitted = front(0.39, 0.59, 8, "prismatic")
    assert find_same_part(fitted, [above], cfg) is None
    fitted.source, fitted.axis = "network", np.array([0.7, 0.7, 0.0]) / np.sqrt(0.98)
    assert find_same_part(fitted, [above], cfg) == 0
    # a fitted drawer lying mostly on a fitted flap's (noisy, too large) segment is another part;
    # unfitted, it is the same
    flap, under = front(0.0, 0.8, 9), front(0.0, 0.25, 10, "prismatic")
    flap.axis = np.array([0.0, 1.0, 0.0])
    assert find_same_part(under, [flap], cfg) is None
    under.source = "network"
    assert find_same_part(under, [flap], cfg) == 0


def test_spread_order_takes_every_cells_best_first():
    from houseditto.pipeline.hotspots import Hotspot

    def h(x, score):
        return Hotspot(np.array([x, 0.2, 1.0]), np.array([1.0, 0.0, 0.0]), score, 0)

    best_first = [h(0.1, 0.99), h(0.5, 0.98), h(0.7, 0.97), h(3.2, 0.7), h(3.4, 0.6), h(6.1, 0.55)]
    order = [round(float(x.point[0]), 1) for x in spread_order(best_first, 1.0)]
    assert order == [0.1, 3.2, 6.1, 0.5, 3.4, 0.7]
    assert spread_order(best_first, 0.0) == best_first
