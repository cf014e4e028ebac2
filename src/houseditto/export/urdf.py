"""The digital twin as one URDF: the static scan as a mesh plus collision boxes, each part a jointed box.

Frames (world, z up, metres, radians, kilograms): the base link ``scene_static`` is the world frame.
Each part's joint has its origin at the part's pivot (revolute: on the axis; prismatic: the part's
centre) with the world's orientation, its ``axis`` the estimated unit axis, and limits the observed
range; the zero state is the scanned state. The part's link carries an oriented box fitted to its
segment (:func:`houseditto.export.boxes.oriented_box`) as visual and collision geometry, and a solid
box's inertia (``PART_MASS_KG``) whose ``<inertial><origin rpy>`` is the box's rotation: the
``ixx iyy izz`` written are the principal moments about the box's own axes (PyBullet reads them
with ``flags=URDF_USE_INERTIA_FROM_FILE``; without, it recomputes them from the collision box).
Links are named ``part_XX_<label>`` (:mod:`houseditto.export.labels`), joints ``joint_<id>``. The collision box is
the fitted box shrunk clear of earlier parts' collision boxes (:func:`part_collision_boxes`), so
closed neighbouring fronts do not touch (MuJoCo collides sibling links; PyBullet does not).

The static scan is visual mesh ``static.obj`` (the exposed faces of ``voxel_m`` cubes around the
static points) and collides as axis-aligned boxes (:mod:`houseditto.export.collision`: why boxes,
and how they are fitted), so a robot or an object rests on the twin's floor and counters in
PyBullet and in MuJoCo. A ``<mujoco><compiler discardvisual="false"/></mujoco>`` element keeps the
visual mesh when MuJoCo loads the URDF (other readers ignore it).
"""

from __future__ import annotations

from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

from houseditto.assets.urdf_model import format_floats
from houseditto.conventions import REVOLUTE
from houseditto.export.boxes import MIN_THICKNESS_M, box_principal_inertia, oriented_box
from houseditto.export.collision import CollisionConfig, static_collision_boxes
from houseditto.export.labels import label_text, part_label, part_name
from houseditto.io_utils import atomic_write_text

__all__ = ["MIN_THICKNESS_M", "PART_CLEARANCE_M", "PART_MASS_KG", "STATIC_VOXEL_M", "oriented_box",
           "part_collision_boxes", "part_joint_name", "part_link_name", "scene_urdf", "voxel_surface_obj",
           "write_scene_urdf"]

STATIC_VOXEL_M = 0.05
PART_MASS_KG = 1.0
PART_CLEARANCE_M = 0.002


def part_link_name(part) -> str:
    """``part_XX_<label>`` (:func:`houseditto.export.labels.part_name`)."""
    return part_name(part)


def part_joint_name(part_id: int) -> str:
    return f"joint_{part_id}"


def voxel_surface_obj(xyz: np.ndarray, voxel_m: float = STATIC_VOXEL_M) -> str:
    """Wavefront OBJ text of the exposed faces of the occupied ``voxel_m`` cubes (world frame)."""
    keys = np.unique(np.floor(np.asarray(xyz) / voxel_m).astype(np.int64), axis=0)
    occupied = {tuple(k) for k in keys.tolist()}
    # (neighbour offset, the face's 4 corners as unit-cube offsets, counter-clockwise seen from outside)
    faces = [((1, 0, 0), [(1, 0, 0), (1, 1, 0), (1, 1, 1), (1, 0, 1)]),
             ((-1, 0, 0), [(0, 0, 0), (0, 0, 1), (0, 1, 1), (0, 1, 0)]),
             ((0, 1, 0), [(0, 1, 0), (0, 1, 1), (1, 1, 1), (1, 1, 0)]),
             ((0, -1, 0), [(0, 0, 0), (1, 0, 0), (1, 0, 1), (0, 0, 1)]),
             ((0, 0, 1), [(0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1)]),
             ((0, 0, -1), [(0, 0, 0), (0, 1, 0), (1, 1, 0), (1, 0, 0)])]
    vertex_id: dict[tuple, int] = {}
    v_lines, f_lines = [], []
    for k in keys.tolist():
        for off, corners in faces:
            if (k[0] + off[0], k[1] + off[1], k[2] + off[2]) in occupied:
                continue
            ids = []
            for c in corners:
                v = (k[0] + c[0], k[1] + c[1], k[2] + c[2])
                if v not in vertex_id:
                    vertex_id[v] = len(vertex_id) + 1
                    v_lines.append("v " + format_floats(np.asarray(v) * voxel_m))
                ids.append(vertex_id[v])
            f_lines.append(f"f {ids[0]} {ids[1]} {ids[2]} {ids[3]}")
    return "# houseditto static scene: exposed voxel faces, metres, world frame\n" + \
        "\n".join(v_lines + f_lines) + "\n"


def _rpy(rot: np.ndarray) -> np.ndarray:
    """URDF roll-pitch-yaw (fixed axes x, y, z: ``R = Rz(yaw) Ry(pitch) Rx(roll)``) of a rotation."""
    from scipy.spatial.transform import Rotation

    return Rotation.from_matrix(np.asarray(rot, dtype=np.float64)).as_euler("xyz")


def _describe(p, label: str) -> str:
    lo, hi = p.range
    if p.joint_type == REVOLUTE:
        how = f"revolute, range {np.rad2deg(lo):.1f} to {np.rad2deg(hi):.1f} deg"
    else:
        how = f"prismatic, range {lo:.3f} to {hi:.3f} m"
    return f"<!-- part {p.id}: {label_text(label)} ({how}) -->"


def static_link_xml(mesh_file: str | None, boxes: tuple[np.ndarray, np.ndarray] | None) -> list[str]:
    out = ['  <link name="scene_static">',
           '    <inertial><mass value="0"/><inertia ixx="0" iyy="0" izz="0" ixy="0" ixz="0" iyz="0"/></inertial>']
    if mesh_file:
        out.append(f'    <visual><geometry><mesh filename={quoteattr(mesh_file)}/></geometry>'
                   '<material name="static"><color rgba="0.7 0.7 0.7 1"/></material></visual>')
    if boxes is not None:
        for k, (lo, hi) in enumerate(zip(*boxes)):
            out.append(f'    <collision name="static_{k}"><origin xyz="{format_floats((lo + hi) / 2.0)}"/>'
                       f'<geometry><box size="{format_floats(hi - lo)}"/></geometry></collision>')
    out.append("  </link>")
    return out


def part_collision_boxes(parts, clearance_m: float = PART_CLEARANCE_M) -> list[tuple | None]:
    """Per part, its collision box ``(centre, rot, size)`` in the scanned state: the fitted box, shrunk
    where it reaches into an earlier part's collision box (+ ``clearance_m``; segments of neighbouring
    fronts bleed into each other); ``None`` if nothing is left."""
    from houseditto.export.boxes import shrink_clear

    out: list[tuple | None] = []
    for p in parts:
        centre, rot, size = oriented_box(p.segment_xyz)
        others = [(c, r, s / 2.0 + clearance_m) for c, r, s in (b for b in out if b is not None)]
        local = rot.T @ centre
        cleared = shrink_clear(local - size / 2.0, local + size / 2.0, rot, others)
        out.append(None if cleared is None else (rot @ ((cleared[0] + cleared[1]) / 2.0), rot,
                                                 cleared[1] - cleared[0]))
    return out


def _precise(v) -> str:
    return " ".join(f"{float(x):.9g}" for x in v)


def _box_xml(centre, rot, size, origin) -> str:
    return (f'<origin xyz="{_precise(centre - origin)}" rpy="{_precise(_rpy(rot))}"/>'
            f'<geometry><box size="{format_floats(size)}"/></geometry>')


def part_xml(p, collision_box: tuple | None = None) -> list[str]:
    """The link and joint of one part (see the module docstring); ``collision_box`` = ``(centre, rot,
    size)`` (world frame, scanned state) replaces the fitted box as collision geometry."""
    label = part_label(p)
    link = part_name(p, label)
    centre, rot, size = oriented_box(p.segment_xyz)
    origin = np.asarray(p.pivot, dtype=np.float64)
    frame = f'<origin xyz="{_precise(centre - origin)}" rpy="{_precise(_rpy(rot))}"/>'
    geom = _box_xml(centre, rot, size, origin)
    collision = f"    <collision>{_box_xml(*collision_box, origin)}</collision>" if collision_box is not None else ""
    inertia = box_principal_inertia(PART_MASS_KG, size)
    lo, hi = p.range
    if hi - lo < 1e-4:
        hi = lo + 1e-4
    return ["  " + _describe(p, label), f"  <link name={quoteattr(link)}>",
            f'    <inertial>{frame}<mass value="{PART_MASS_KG}"/>'
            f'<inertia ixx="{inertia[0]:.9g}" iyy="{inertia[1]:.9g}" izz="{inertia[2]:.9g}" ixy="0" ixz="0" '
            'iyz="0"/></inertial>',
            f'    <visual>{geom}<material name="part{p.id}"><color rgba="0.9 0.45 0.1 1"/></material></visual>',
            *([collision] if collision else []), "  </link>",
            f"  <joint name={quoteattr(part_joint_name(p.id))} "
            f"type={quoteattr('revolute' if p.joint_type == REVOLUTE else 'prismatic')}>"
            f'<parent link="scene_static"/><child link={quoteattr(link)}/>'
            f'<origin xyz="{format_floats(origin)}"/><axis xyz="{format_floats(p.axis)}"/>'
            f'<limit lower="{lo:.6g}" upper="{hi:.6g}" effort="100" velocity="3"/>'
            '<dynamics damping="0.5" friction="0.0"/></joint>']


def scene_urdf(model, mesh_file: str | None = "static.obj",
               static_boxes: tuple[np.ndarray, np.ndarray] | None = None) -> str:
    """URDF text of a :class:`~houseditto.pipeline.scene_model.SceneModel` (see module docstring);
    ``static_boxes`` = (lo (K, 3), hi (K, 3)) world-frame collision boxes of the static scene."""
    out = ['<?xml version="1.0"?>', '<robot name="houseditto_scene">',
           "  <!-- world frame, z up, metres, radians, kilograms; joint state 0 = the scanned state -->",
           '  <mujoco><compiler discardvisual="false" strippath="false"/></mujoco>',
           *static_link_xml(mesh_file, static_boxes)]
    for p, box in zip(model.parts, part_collision_boxes(model.parts)):
        out += part_xml(p, box)
    out.append("</robot>")
    return "\n".join(out) + "\n"


def write_scene_urdf(model, out_dir: str | Path, collision: CollisionConfig | None = None) -> Path:
    """Write ``scene.urdf`` (with static collision boxes fitted by ``collision``, default
    :class:`CollisionConfig`) and ``static.obj`` into ``out_dir``; returns the URDF path."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    mesh = None
    if len(model.static_xyz):
        atomic_write_text(out / "static.obj", voxel_surface_obj(model.static_xyz))
        mesh = "static.obj"
    boxes = static_collision_boxes(model.static_xyz, model.parts, collision or CollisionConfig())
    atomic_write_text(out / "scene.urdf", scene_urdf(model, mesh, boxes))
    return out / "scene.urdf"
