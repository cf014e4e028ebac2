"""The digital twin export: part labels, inertial frames, PLY clouds, and the twin in PyBullet,
MuJoCo and yourdfpy (static collision: a ball comes to rest on the twin's floor and counter)."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from houseditto.export.boxes import box_inertia_tensor, oriented_box
from houseditto.export.labels import DOOR, DRAWER, FLAP, LID, PART, SLIDING_PANEL, part_label, part_labels
from houseditto.export.twin import write_twin
from houseditto.pipeline.scene_model import DiscoveredPart, SceneModel

SPACING = 0.02


def _rect(origin, u, v, spacing=SPACING) -> np.ndarray:
    """Points on the rectangle origin + a·u + b·v, a, b in [0, 1] (world frame, metres)."""
    origin, u, v = (np.asarray(x, dtype=np.float64) for x in (origin, u, v))
    na = max(int(np.linalg.norm(u) / spacing), 1) + 1
    nb = max(int(np.linalg.norm(v) / spacing), 1) + 1
    a, b = np.meshgrid(np.linspace(0, 1, na), np.linspace(0, 1, nb))
    return origin + a.reshape(-1, 1) * u + b.reshape(-1, 1) * v


def _part(i, joint_type, axis, pivot_on_axis, front, rng, hi) -> DiscoveredPart:
    axis = np.asarray(axis, dtype=np.float64)
    seg = front + rng.normal(0, 0.002, front.shape)
    centre = seg.mean(axis=0)
    if joint_type == "revolute":
        q = np.asarray(pivot_on_axis, dtype=np.float64)
        pivot = q + ((centre - q) @ axis) * axis
    else:
        pivot = centre
    return DiscoveredPart(i, joint_type, axis, pivot, (0.0, hi), seg.astype(np.float32), seg.astype(np.float32),
                          hi, "geometry")


def cabinet_room(noise_m: float = 0.005, seed: int = 0) -> SceneModel:
    """A scan-like room: noisy floor (z = 0) and wall, a cabinet (counter top at z = 0.8) with a door,
    a drawer and a sliding panel, an oven-like box with a bottom-hinged flap, a chest with a lid."""
    rng = np.random.default_rng(seed)
    ex, ey, ez = np.eye(3)
    static = [
        _rect((-0.4, -1.5, 0.0), 3.4 * ex, 3.0 * ey),  # floor (parts of it under furniture are hidden)
        _rect((-0.4, -1.5, 0.0), 3.0 * ey, 2.5 * ez),  # wall
        _rect((-0.4, -0.6, 0.8), 0.6 * ex, 1.2 * ey),  # cabinet top
        _rect((-0.4, -0.6, 0.0), 0.6 * ex, 0.8 * ez), _rect((-0.4, 0.6, 0.0), 0.6 * ex, 0.8 * ez),  # its sides
        _rect((-0.4, -1.4, 0.9), 0.6 * ex, 0.6 * ey),  # oven top
        _rect((0.2, -1.4, 0.6), 0.6 * ey, 0.3 * ez),  # oven front above its flap
        _rect((1.5, 0.8, 0.0), 0.5 * ex, 0.5 * ez), _rect((1.5, 1.2, 0.0), 0.5 * ex, 0.5 * ez),  # chest sides
        _rect((1.5, 0.8, 0.0), 0.4 * ey, 0.5 * ez),  # chest front
    ]
    xyz = np.concatenate(static)
    hidden = (xyz[:, 0] > -0.4) & (xyz[:, 0] < 0.2) & (xyz[:, 1] > -1.4) & (xyz[:, 1] < 0.6) & (xyz[:, 2] < 0.01)
    hidden |= (xyz[:, 0] > 1.5) & (xyz[:, 0] < 2.0) & (xyz[:, 1] > 0.8) & (xyz[:, 1] < 1.2) & (xyz[:, 2] < 0.01)
    xyz = xyz[~hidden] + rng.normal(0, noise_m, (int((~hidden).sum()), 3))
    rgb = np.clip(0.5 + 0.1 * rng.standard_normal(xyz.shape), 0, 1).astype(np.float32)
    parts = [
        _part(0, "revolute", (0, 0, -1), (0.2, -0.6, 0.0), _rect((0.2, -0.6, 0.05), 0.6 * ey, 0.55 * ez), rng, 1.4),
        _part(1, "prismatic", (1, 0, 0), None, _rect((0.2, -0.6, 0.62), 1.2 * ey, 0.16 * ez), rng, 0.35),
        _part(2, "prismatic", (0, 1, 0), None, _rect((0.2, 0.0, 0.05), 0.6 * ey, 0.55 * ez), rng, 0.3),
        _part(3, "revolute", (0, 1, 0), (0.2, 0.0, 0.1), _rect((0.2, -1.35, 0.1), 0.5 * ey, 0.45 * ez), rng, 1.5),
        _part(4, "revolute", (0, 1, 0), (2.0, 0.0, 0.5), _rect((1.5, 0.8, 0.5), 0.5 * ex, 0.4 * ey), rng, 1.2),
    ]
    return SceneModel(parts, xyz.astype(np.float32), rgb, "test")


EXPECTED_LABELS = {0: DOOR, 1: DRAWER, 2: SLIDING_PANEL, 3: FLAP, 4: LID}


@pytest.fixture(scope="module")
def twin(tmp_path_factory) -> tuple[SceneModel, dict[str, Path]]:
    model = cabinet_room()
    return model, write_twin(model, tmp_path_factory.mktemp("twin"))


def test_part_labels_from_joint_and_front():
    model = cabinet_room()
    assert part_labels(model.parts) == EXPECTED_LABELS
    rng = np.random.default_rng(1)
    ey, ez = np.eye(3)[1:]
    front = _rect((0.5, 0.0, 1.2), 0.6 * ey, 0.4 * ez)
    top_hinged = _part(9, "revolute", (0, -1, 0), (0.5, 0.0, 1.6), front, rng, 1.0)  # wall-cabinet flap opening up
    assert part_label(top_hinged) == LID
    oblique = _part(10, "revolute", (0.0, 0.7, 0.7), (0.5, 0.0, 1.2), front, rng, 1.0)
    assert part_label(oblique) == PART
    lift = _part(11, "prismatic", (0, 0, 1), None, front, rng, 0.3)  # a sash sliding up in its own plane
    assert part_label(lift) == SLIDING_PANEL


def _rpy_matrix(rpy) -> np.ndarray:
    """URDF rpy by hand: R = Rz(yaw) @ Ry(pitch) @ Rx(roll)."""
    r, p, y = rpy
    rx = np.array([[1, 0, 0], [0, np.cos(r), -np.sin(r)], [0, np.sin(r), np.cos(r)]])
    ry = np.array([[np.cos(p), 0, np.sin(p)], [0, 1, 0], [-np.sin(p), 0, np.cos(p)]])
    rz = np.array([[np.cos(y), -np.sin(y), 0], [np.sin(y), np.cos(y), 0], [0, 0, 1]])
    return rz @ ry @ rx


def _floats(text: str) -> np.ndarray:
    return np.array([float(v) for v in text.split()])


def test_box_inertia_by_hand():
    c, s = np.cos(np.pi / 6), np.sin(np.pi / 6)
    rot = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])
    tensor = box_inertia_tensor(12.0, rot, np.array([1.0, 2.0, 3.0]))  # principal moments 13, 10, 5
    assert np.allclose(np.diag(tensor), [13 * c * c + 10 * s * s, 13 * s * s + 10 * c * c, 5.0])
    assert np.isclose(tensor[0, 1], (13 - 10) * c * s) and np.allclose(tensor[:, 2], [0, 0, 5])


def test_box_overlaps_by_hand_all_pairs_at_once():
    from houseditto.export.boxes import boxes_overlap, shrink_clear

    c, s = np.cos(np.pi / 4), np.sin(np.pi / 4)
    turned = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])  # 45° about z: reaches 0.707 along x
    half = np.full(3, 0.5)
    centres = np.array([[0.9, 0, 0], [1.1, 0, 0], [1.15, 0, 0], [1.25, 0, 0], [0.9, 0.9, 0.0]])
    rots = np.array([np.eye(3), np.eye(3), turned, turned, turned])
    # unit cubes 0.9 and 1.1 apart; the turned cube 1.15 (corner in) and 1.25 (clear) away; a corner
    # 0.9 away along both x and y clears the cube's corner only through the turned cube's face axis
    assert boxes_overlap(np.zeros(3), np.eye(3), half, centres, rots, np.tile(half, (5, 1))).tolist() == \
        [True, False, True, False, False]
    # an obstacle cut off the box's +x side, the next one then clear of it
    lo, hi = shrink_clear(np.full(3, -0.5), np.full(3, 0.5), np.eye(3), [(np.array([0.9, 0, 0]), np.eye(3), half),
                                                                          (np.array([0.2, 0, 0]), np.eye(3), half)])
    assert np.allclose(lo, [-0.5, -0.5, -0.5]) and np.allclose(hi, [-0.3, 0.5, 0.5])


def test_urdf_inertia_is_the_box_inertia(twin):
    """The tensor each link's <inertial> describes (rpy-rotated principal moments) equals the solid box's
    tensor computed in the world frame; pybullet reads the same."""
    import pybullet as pb

    from houseditto.conventions import quat_to_matrix

    model, paths = twin
    root = ET.parse(paths["urdf"]).getroot()
    links = {lk.get("name"): lk for lk in root.findall("link")}
    cid = pb.connect(pb.DIRECT)
    try:
        # without URDF_USE_INERTIA_FROM_FILE pybullet recomputes the moments from the collision box
        body = pb.loadURDF(str(paths["urdf"]), useFixedBase=True, flags=pb.URDF_USE_INERTIA_FROM_FILE,
                           physicsClientId=cid)
        for j, p in enumerate(model.parts):
            centre, rot, size = oriented_box(p.segment_xyz)
            want = box_inertia_tensor(1.0, rot, size)
            assert abs(np.linalg.det(rot) - 1) < 1e-9 and not np.allclose(rot, np.eye(3), atol=0.1)
            link = links[f"part_{p.id:02d}_{EXPECTED_LABELS[p.id]}"]
            origin, inertia = link.find("inertial/origin"), link.find("inertial/inertia")
            r = _rpy_matrix(_floats(origin.get("rpy")))
            moments = np.array([float(inertia.get(k)) for k in ("ixx", "iyy", "izz")])
            assert all(float(inertia.get(k)) == 0.0 for k in ("ixy", "ixz", "iyz"))
            tol = 1e-6 * np.trace(want)
            assert np.allclose(r @ np.diag(moments) @ r.T, want, rtol=0, atol=tol)
            assert np.allclose(_floats(origin.get("xyz")), centre - p.pivot, atol=1e-5)
            info = pb.getDynamicsInfo(body, j, physicsClientId=cid)
            r_pb = quat_to_matrix(info[4])
            assert np.allclose(r_pb @ np.diag(info[2]) @ r_pb.T, want, rtol=0, atol=1e3 * tol)  # float32 inside
    finally:
        pb.disconnect(cid)


def test_ply_clouds_read_back(twin):
    from houseditto.scan_io import read_ply

    model, paths = twin
    assert paths["static"].name == "static.ply"
    assert sorted(p.name for p in (paths["urdf"].parent / "parts").glob("*.ply")) == sorted(
        [f"part_{i:02d}_{lab}.ply" for i, lab in EXPECTED_LABELS.items()]
        + [f"part_{i:02d}_{lab}_opened.ply" for i, lab in EXPECTED_LABELS.items()])
    head = paths["static"].read_bytes()[:200]
    assert head.startswith(b"ply\nformat binary_little_endian 1.0\nelement vertex ")
    assert b"property float x\nproperty float y\nproperty float z\n" \
           b"property uchar red\nproperty uchar green\nproperty uchar blue\nend_header\n" in head
    xyz, rgb = read_ply(paths["static"])
    assert np.array_equal(xyz, model.static_xyz.astype(np.float32))
    assert np.abs(rgb - model.static_rgb).max() <= 0.5 / 255 + 1e-6
    colours = set()
    for p in model.parts:
        xyz, rgb = read_ply(paths[f"part_{p.id}"])
        assert np.array_equal(xyz, p.segment_xyz) and len(np.unique(rgb, axis=0)) == 1
        colours.add(tuple(rgb[0]))
    assert len(colours) == len(model.parts)
    xyz, _ = read_ply(paths["segmented"])
    assert len(xyz) == len(model.static_xyz) + sum(len(p.segment_xyz) for p in model.parts)
    trimesh = pytest.importorskip("trimesh")
    cloud = trimesh.load(paths[f"part_{model.parts[0].id}"])
    assert np.allclose(cloud.vertices, model.parts[0].segment_xyz, atol=1e-6)


def _pybullet_drop(urdf: Path, drops, seconds: float = 2.0, radius: float = 0.05) -> list[float]:
    """Final z of a ball dropped from each (x, y, z) onto the twin, one after the other."""
    import pybullet as pb

    cid = pb.connect(pb.DIRECT)
    try:
        body = pb.loadURDF(str(urdf), useFixedBase=True, physicsClientId=cid)
        assert len(pb.getCollisionShapeData(body, -1, physicsClientId=cid)) > 10  # the static scene collides
        pb.setGravity(0, 0, -9.81, physicsClientId=cid)
        shape = pb.createCollisionShape(pb.GEOM_SPHERE, radius=radius, physicsClientId=cid)
        out = []
        for pos in drops:
            ball = pb.createMultiBody(0.2, shape, basePosition=pos, physicsClientId=cid)
            for _ in range(int(seconds * 240)):
                pb.stepSimulation(physicsClientId=cid)
            out.append(pb.getBasePositionAndOrientation(ball, physicsClientId=cid)[0][2])
            pb.removeBody(ball, physicsClientId=cid)
        return out
    finally:
        pb.disconnect(cid)


def _mujoco_drop(urdf: Path, drops, seconds: float = 2.0, radius: float = 0.05) -> list[float]:
    mujoco = pytest.importorskip("mujoco")
    out = []
    for pos in drops:
        spec = mujoco.MjSpec.from_file(str(urdf))
        ball = spec.worldbody.add_body(name="ball", pos=list(pos))
        ball.add_freejoint()
        ball.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[radius, 0, 0], mass=0.2)
        model = spec.compile()
        data = mujoco.MjData(model)
        while data.time < seconds:
            mujoco.mj_step(model, data)
        out.append(float(data.xpos[model.body("ball").id][2]))
    return out


DROPS = [(1.0, -0.5, 0.5), (-0.1, 0.0, 1.2), (2.5, 1.2, 0.3)]  # floor, counter top, floor by the wall's end
TOPS = [0.0, 0.8, 0.0]


def test_pybullet_ball_rests_on_floor_and_counter(twin):
    _, paths = twin
    for z, top in zip(_pybullet_drop(paths["urdf"], DROPS), TOPS):
        assert abs(z - 0.05 - top) < 0.01, (z, top)


def test_pybullet_each_joint_moves_over_its_limits(twin):
    import pybullet as pb

    model, paths = twin
    cid = pb.connect(pb.DIRECT)
    try:
        body = pb.loadURDF(str(paths["urdf"]), useFixedBase=True, physicsClientId=cid)
        pb.setGravity(0, 0, -9.81, physicsClientId=cid)
        for j, p in enumerate(model.parts):
            lo, hi = pb.getJointInfo(body, j, physicsClientId=cid)[8:10]
            assert (lo, hi) == pytest.approx(p.range, abs=1e-5)
            for target in (hi, lo):
                pb.setJointMotorControl2(body, j, pb.POSITION_CONTROL, targetPosition=target, force=200,
                                         physicsClientId=cid)
                for _ in range(480):
                    pb.stepSimulation(physicsClientId=cid)
                assert pb.getJointState(body, j, physicsClientId=cid)[0] == pytest.approx(target, abs=0.02)
    finally:
        pb.disconnect(cid)


def test_mujoco_loads_the_twin_with_static_collision_and_a_ball_rests(twin):
    mujoco = pytest.importorskip("mujoco")
    model, paths = twin
    m = mujoco.MjModel.from_xml_path(str(paths["urdf"]))
    n_static = len(ET.parse(paths["urdf"]).getroot().findall("link[@name='scene_static']/collision"))
    static_geoms = [g for g in range(m.ngeom) if m.body_weldid[m.geom_bodyid[g]] == 0]
    colliding = [g for g in static_geoms if m.geom_contype[g] or m.geom_conaffinity[g]]
    assert n_static > 10 and len(colliding) == n_static
    assert any(m.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH for g in static_geoms)  # the visual mesh kept
    assert m.njnt == len(model.parts)
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    assert d.ncon == 0  # closed parts touch neither the static scene nor each other
    for z, top in zip(_mujoco_drop(paths["urdf"], DROPS), TOPS):
        assert abs(z - 0.05 - top) < 0.01, (z, top)


def test_mujoco_each_joint_moves_over_its_limits(twin):
    """Pushed open and closed, one at a time, every joint reaches both limits: nothing static blocks it."""
    mujoco = pytest.importorskip("mujoco")
    model, paths = twin
    m = mujoco.MjModel.from_xml_path(str(paths["urdf"]))
    for j, p in enumerate(model.parts):
        jid = m.joint(f"joint_{p.id}").id
        assert m.jnt_range[jid] == pytest.approx(p.range, abs=1e-5)
        d = mujoco.MjData(m)
        for push, limit in ((8.0, p.range[1]), (-8.0, p.range[0])):
            d.qfrc_applied[:] = 0.0
            d.qfrc_applied[m.jnt_dofadr[jid]] = push
            for _ in range(int(1.5 / m.opt.timestep)):
                mujoco.mj_step(m, d)
            # MuJoCo's limits are soft: pushed against one, a joint sinks a little past it
            past = (d.qpos[m.jnt_qposadr[jid]] - limit) * np.sign(push)
            assert -0.03 < past < 0.1, (j, push, past)


def test_yourdfpy_reads_the_twin(twin):
    yourdfpy = pytest.importorskip("yourdfpy")
    model, paths = twin
    robot = yourdfpy.URDF.load(str(paths["urdf"]), load_meshes=True)
    assert len(robot.actuated_joint_names) == len(model.parts)
    assert {f"part_{i:02d}_{lab}" for i, lab in EXPECTED_LABELS.items()} <= set(robot.link_map)
    assert robot.validate()


@pytest.fixture(scope="module")
def recorded_scan_twin(tmp_path_factory) -> tuple[SceneModel, Path]:
    """The twin of the committed real-world-style scan (noisy: floor σ ≈ 1.4 cm; y up), parts left out."""
    from houseditto.scan_io import load_scan

    scan = load_scan(Path(__file__).resolve().parents[1] / "examples" / "recorded_cabinet" / "scan.ply", up="y")
    model = SceneModel([], scan.xyz, scan.rgb, "recorded_cabinet")
    out = tmp_path_factory.mktemp("recorded_twin")
    return model, write_twin(model, out)["urdf"]


def test_recorded_twin_holds_a_ball_on_its_noisy_floor(recorded_scan_twin):
    model, urdf = recorded_scan_twin
    drop = np.array([1.5, 0.0])
    near = np.linalg.norm(model.static_xyz[:, :2] - drop, axis=1) < 0.15
    floor = float(np.median(model.static_xyz[near & (model.static_xyz[:, 2] < 0.1), 2]))
    assert abs(floor) < 0.01 and np.std(model.static_xyz[near, 2]) > 0.01  # noisy, as a real scan
    for z in _pybullet_drop(urdf, [(*drop, 0.5)]) + _mujoco_drop(urdf, [(*drop, 0.5)]):
        assert abs(z - 0.05 - floor) < 0.01, (z, floor)


def test_static_boxes_sit_on_the_surfaces_and_clear_every_sweep(twin):
    from houseditto.export.boxes import boxes_overlap, swept_boxes
    from houseditto.export.collision import CollisionConfig, static_collision_boxes

    model, _ = twin
    cfg = CollisionConfig()
    lo, hi = static_collision_boxes(model.static_xyz, model.parts, cfg)
    assert 10 < len(lo) < 400 and np.all(hi > lo)
    floor = np.all((lo[:, :2] <= [1.0, -0.5]) & (hi[:, :2] >= [1.0, -0.5]), axis=1)
    assert floor.sum() == 1 and abs(hi[floor, 2][0]) < 0.003  # the median of a noisy floor, not its top
    assert np.prod((hi - lo)[floor][0, :2]) > 1.0  # one big box, not a voxel carpet
    for p in model.parts:
        sweep = swept_boxes(p, cfg.keepout_margin_m - 1e-4)
        for a, b in zip(lo, hi):
            assert not boxes_overlap((a + b) / 2, np.eye(3), (b - a) / 2, *sweep).any(), (p.id, a, b)
