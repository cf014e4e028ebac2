"""The ``scene.json`` format: a list of URDF objects with poses, the one way scenes are loaded.

Format (version 1), metres, world frame z up, quaternions (x, y, z, w)::

    {"format_version": 1,
     "name": "optional scene name",
     "meta": {... optional, free-form ...},
     "objects": [{"urdf": "rel/path.urdf",          # relative to the JSON file (or absolute)
                  "position": [x, y, z],
                  "orientation_xyzw": [0, 0, 0, 1],
                  "scale": 1.0,                     # optional, default 1
                  "name": "fridge_0",               # optional, default derived from the file name
                  "category": "refrigerator",       # optional, default "unknown"
                  "fixed_base": true}]}             # optional, default true

Keys not listed here are an error (a typo must not be silently ignored); values are strictly typed
(``true`` is not a number, ``"1"`` is not a number). Each URDF is checked too (see
:func:`~houseditto.assets.urdf_model.read_urdf`). ``load_scene(path, confine=True)`` refuses URDF and
mesh paths that leave the scene folder (for scenes from untrusted sources).

``meta.floor_slab_margin_m`` (optional, metres, in [0, :data:`FLOOR_SLAB_MAX_MARGIN_M`]): the simulated
world adds a grey floor slab, top at z = 0, under every object's footprint grown by this margin — for
scenes that bring no floor.

A lone ``.urdf`` file is a scene too (:func:`urdf_scene`): the object alone, fixed, unrotated, standing
on such a floor (its base at (0, 0, lift) with the lift that puts its lowest point at z = 0, recorded
as ``meta.lone_urdf_lift_m``) — so ``houseditto run --scene cabinet.urdf`` works on a user's asset as
it is; results are in that world frame (the URDF's frame raised by the lift).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from houseditto.errors import InputFileError
from houseditto.io_utils import (
    MAX_PATH_CHARS,
    as_bool,
    as_finite_float,
    as_list,
    as_str,
    as_unit_vector,
    as_vec3,
    atomic_write_json,
    checked_path,
    is_dir,
    is_file,
    read_json_document,
    require_keys,
    resolve_inside,
    short,
)

SCENE_FORMAT_VERSION = 1
FLOOR_SLAB_MARGIN_KEY = "floor_slab_margin_m"
LONE_URDF_FLOOR_MARGIN_M = 1.0
"""Floor around a lone URDF beyond its footprint (m): room for doors to swing and for the scan's eyes."""
FLOOR_SLAB_MAX_MARGIN_M = 100.0
"""Largest ``meta.floor_slab_margin_m`` accepted (m): a floor wider than a building is a typo."""
_OBJECT_KEYS = {"urdf", "position", "orientation_xyzw", "scale", "name", "category", "fixed_base"}


@dataclass(frozen=True)
class SceneObject:
    """One object: ``urdf`` absolute path; ``position`` (3,) m; ``orientation_xyzw`` (4,) unit."""

    urdf: Path
    position: tuple[float, float, float]
    orientation_xyzw: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0)
    scale: float = 1.0
    name: str = ""
    category: str = "unknown"
    fixed_base: bool = True


@dataclass
class SceneSpec:
    objects: list[SceneObject]
    name: str = "scene"
    meta: dict = field(default_factory=dict)
    path: Path | None = None

    def save(self, path: str | Path) -> Path:
        """Write ``scene.json`` (atomic); URDF paths are stored relative to it where possible."""
        path = Path(path)
        root = path.parent.resolve()
        objs = []
        for o in self.objects:
            try:
                rel = str(Path(o.urdf).resolve().relative_to(root))
            except ValueError:
                rel = str(Path(o.urdf).resolve())
            objs.append({"urdf": rel, "position": [float(x) for x in o.position],
                         "orientation_xyzw": [float(x) for x in o.orientation_xyzw], "scale": float(o.scale),
                         "name": o.name, "category": o.category, "fixed_base": bool(o.fixed_base)})
        atomic_write_json(path, {"format_version": SCENE_FORMAT_VERSION, "name": self.name, "meta": self.meta,
                                 "objects": objs})
        return path


def is_urdf_path(path: str | Path) -> bool:
    """Whether ``path`` names a URDF file (by its suffix, in any case)."""
    return Path(path).suffix.lower() == ".urdf"


def resolve_scene_path(path: str | Path) -> Path:
    """A ``scene.json`` file, a folder holding one, or a lone ``.urdf`` file."""
    path = checked_path(path)
    if is_urdf_path(path):
        if not is_file(path):
            raise InputFileError(path, "no such URDF file")
        return path
    if is_dir(path):
        path = path / "scene.json"
    if not is_file(path):
        raise InputFileError(path, "no such scene file (give a scene.json or a folder holding one)")
    return path


def load_scene(path: str | Path, confine: bool = False) -> SceneSpec:
    """Read and validate a ``scene.json`` and the URDFs it names (see
    :func:`~houseditto.assets.urdf_model.read_urdf`), or a lone URDF (:func:`urdf_scene`); every
    problem is an :class:`InputFileError` naming the file. With ``confine`` the URDF paths and the
    mesh paths inside the URDFs must lie in the scene file's folder: an absolute path, or ``..`` (or
    a link) leaving it, is refused."""
    from houseditto.assets.urdf_model import read_urdf

    path = resolve_scene_path(path)
    if is_urdf_path(path):
        return urdf_scene(path, confine)
    doc = read_json_document(path, SCENE_FORMAT_VERSION)
    require_keys(doc, path, required=("format_version", "objects"), optional=("name", "meta"))
    objects = as_list(doc["objects"], path, "'objects'", nonempty=True)
    root = path.parent
    out, names, checked = [], set(), set()
    for i, o in enumerate(objects):
        where = f"objects[{i}]"
        require_keys(o, path, required=("urdf", "position"), optional=sorted(_OBJECT_KEYS), where=where)
        rel = as_str(o["urdf"], path, f"{where}.urdf", nonempty=True, max_chars=MAX_PATH_CHARS)
        urdf = resolve_inside(root, rel, path, f"{where}.urdf", confine)
        if not is_file(urdf):
            raise InputFileError(path, f"{where}: URDF file {short(rel, 80)!r} not found "
                                       f"(looked at {short(urdf, 200)})")
        pos = tuple(float(v) for v in as_vec3(o["position"], path, f"{where}.position"))
        quat = tuple(float(v) for v in as_unit_vector(o.get("orientation_xyzw", [0, 0, 0, 1]), path,
                                                       f"{where}.orientation_xyzw", 4, name="quaternion"))
        scale = as_finite_float(o.get("scale", 1.0), path, f"{where}.scale", positive=True)
        name = as_str(o["name"], path, f"{where}.name", nonempty=True) if "name" in o else f"{urdf.stem}_{i}"
        if name in names:
            raise InputFileError(path, f"{where}: duplicate object name {name!r}")
        names.add(name)
        fixed = as_bool(o.get("fixed_base", True), path, f"{where}.fixed_base")
        category = as_str(o.get("category", "unknown"), path, f"{where}.category", nonempty=True)
        urdf = urdf.resolve()
        if urdf not in checked:
            read_urdf(urdf, confine_to=root if confine else None)
            checked.add(urdf)
        out.append(SceneObject(urdf, pos, quat, scale, name, category, fixed))
    meta = doc.get("meta", {})
    if not isinstance(meta, dict):
        raise InputFileError(path, "'meta' must be a JSON object")
    if FLOOR_SLAB_MARGIN_KEY in meta:
        margin = as_finite_float(meta[FLOOR_SLAB_MARGIN_KEY], path, f"meta.{FLOOR_SLAB_MARGIN_KEY}", minimum=0.0,
                                 maximum=FLOOR_SLAB_MAX_MARGIN_M)
        meta = {**meta, FLOOR_SLAB_MARGIN_KEY: margin}
    name = as_str(doc["name"], path, "name") if "name" in doc else path.parent.name
    return SceneSpec(out, name, meta, path)


def urdf_scene(path: str | Path, confine: bool = False) -> SceneSpec:
    """A scene of one URDF object (checked by :func:`~houseditto.assets.urdf_model.read_urdf`): named
    ``STEM_0``, unrotated, unit scale, fixed, its base at (0, 0, lift) — lifted so that its lowest point
    stands on the floor slab at z = 0 (module docstring); ``confine`` keeps its meshes in the URDF's folder."""
    from houseditto.assets.urdf_model import read_urdf

    path = Path(path)
    read_urdf(path, confine_to=path.parent if confine else None)
    urdf = path.resolve()
    lift = -_lowest_z(urdf, path)
    meta = {FLOOR_SLAB_MARGIN_KEY: LONE_URDF_FLOOR_MARGIN_M, "lone_urdf_lift_m": lift}
    return SceneSpec([SceneObject(urdf, (0.0, 0.0, lift), name=f"{urdf.stem}_0")], urdf.stem, meta, path)


def _lowest_z(urdf: Path, where: Path) -> float:
    """Lowest z (m) of the URDF's links at its base frame, as PyBullet loads it (fixed base, at rest)."""
    import pybullet as pb

    cid = pb.connect(pb.DIRECT)
    try:
        body = pb.loadURDF(str(urdf), useFixedBase=True, physicsClientId=cid)
        links = range(-1, pb.getNumJoints(body, physicsClientId=cid))
        return float(min(pb.getAABB(body, k, physicsClientId=cid)[0][2] for k in links))
    except pb.error:
        raise InputFileError(where, "PyBullet could not load this URDF") from None
    finally:
        pb.disconnect(physicsClientId=cid)
