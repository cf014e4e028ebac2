"""The digital twin as one URDF: the static scan as a mesh, each discovered part a jointed box.

Frames (world, z up, metres, radians): the base link ``scene_static`` is the world frame. Each part's
joint has its origin at the part's pivot (revolute: on the axis; prismatic: the part's centre) with
the world's orientation, its ``axis`` the estimated unit axis, and limits the observed range; the
zero state is the scanned state. The part's link carries an oriented box fitted to its segment
(principal axes of the points, 2nd–98th percentile extents, at least ``min_thickness_m``) as visual
and collision geometry. The static scan is a visual-only mesh (``static.obj``: the exposed faces of
``voxel_m`` cubes around the static points), because PyBullet would take the convex hull of a
concave collision mesh and fill the room with it.
"""

from __future__ import annotations

from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

from houseditto.assets.urdf_model import format_floats
from houseditto.conventions import REVOLUTE, matrix_to_quat
from houseditto.io_utils import atomic_write_text

MIN_THICKNESS_M = 0.01
STATIC_VOXEL_M = 0.05


def part_link_name(part_id: int) -> str:
    return f"part_{part_id}"


def part_joint_name(part_id: int) -> str:
    return f"joint_{part_id}"


def oriented_box(xyz: np.ndarray,
                 min_thickness_m: float = MIN_THICKNESS_M) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(centre (3,), rotation (3, 3) whose columns are the box axes, size (3,)) of a point set."""
    xyz = np.asarray(xyz, dtype=np.float64)
    mean = xyz.mean(axis=0)
    _, _, vt = np.linalg.svd(xyz - mean, full_matrices=False)
    rot = vt.T
    if np.linalg.det(rot) < 0:
        rot[:, 2] *= -1
    local = (xyz - mean) @ rot
    lo, hi = np.percentile(local, 2, axis=0), np.percentile(local, 98, axis=0)
    size = np.maximum(hi - lo, min_thickness_m)
    return mean + rot @ ((lo + hi) / 2.0), rot, size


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
    from scipy.spatial.transform import Rotation

    return Rotation.from_quat(matrix_to_quat(rot)).as_euler("xyz")


def scene_urdf(model, mesh_file: str | None = "static.obj") -> str:
    """URDF text of a :class:`~houseditto.pipeline.scene_model.SceneModel` (see module docstring)."""
    out = ['<?xml version="1.0"?>', '<robot name="houseditto_scene">', '  <link name="scene_static">',
           '    <inertial><mass value="0"/><inertia ixx="0" iyy="0" izz="0" ixy="0" ixz="0" iyz="0"/></inertial>']
    if mesh_file:
        out.append(f'    <visual><geometry><mesh filename={quoteattr(mesh_file)}/></geometry>'
                   '<material name="static"><color rgba="0.7 0.7 0.7 1"/></material></visual>')
    out.append("  </link>")
    for p in model.parts:
        centre, rot, size = oriented_box(p.segment_xyz)
        origin = np.asarray(p.pivot, dtype=np.float64)
        geom = (f'<origin xyz="{format_floats(centre - origin)}" rpy="{format_floats(_rpy(rot))}"/>'
                f'<geometry><box size="{format_floats(size)}"/></geometry>')
        m = 1.0
        inertia = m / 12.0 * np.array([size[1] ** 2 + size[2] ** 2, size[0] ** 2 + size[2] ** 2,
                                       size[0] ** 2 + size[1] ** 2])
        lo, hi = p.range
        if hi - lo < 1e-4:
            hi = lo + 1e-4
        out += [f"  <link name={quoteattr(part_link_name(p.id))}>",
                f'    <inertial><origin xyz="{format_floats(centre - origin)}"/><mass value="{m}"/>'
                f'<inertia ixx="{inertia[0]:.6g}" iyy="{inertia[1]:.6g}" izz="{inertia[2]:.6g}" ixy="0" ixz="0" '
                'iyz="0"/></inertial>',
                f'    <visual>{geom}<material name="part{p.id}"><color rgba="0.9 0.45 0.1 1"/></material></visual>',
                f"    <collision>{geom}</collision>", "  </link>",
                f"  <joint name={quoteattr(part_joint_name(p.id))} "
                f"type={quoteattr('revolute' if p.joint_type == REVOLUTE else 'prismatic')}>"
                f'<parent link="scene_static"/><child link={quoteattr(part_link_name(p.id))}/>'
                f'<origin xyz="{format_floats(origin)}"/><axis xyz="{format_floats(p.axis)}"/>'
                f'<limit lower="{lo:.6g}" upper="{hi:.6g}" effort="100" velocity="3"/>'
                '<dynamics damping="0.5" friction="0.0"/></joint>']
    out.append("</robot>")
    return "\n".join(out) + "\n"


def write_scene_urdf(model, out_dir: str | Path) -> Path:
    """Write ``scene.urdf`` and ``static.obj`` into ``out_dir``; returns the URDF path."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    mesh = None
    if len(model.static_xyz):
        atomic_write_text(out / "static.obj", voxel_surface_obj(model.static_xyz))
        mesh = "static.obj"
    atomic_write_text(out / "scene.urdf", scene_urdf(model, mesh))
    return out / "scene.urdf"
