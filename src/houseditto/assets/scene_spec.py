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

Keys not listed here are an error (a typo must not be silently ignored).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from houseditto.errors import InputFileError
from houseditto.io_utils import atomic_write_json, read_json_document

SCENE_FORMAT_VERSION = 1
_TOP_KEYS = {"format_version", "objects", "name", "meta"}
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


def resolve_scene_path(path: str | Path) -> Path:
    """A ``scene.json`` file, or a folder holding one."""
    path = Path(path)
    if path.is_dir():
        path = path / "scene.json"
    if not path.is_file():
        raise InputFileError(path, "no such scene file (give a scene.json or a folder holding one)")
    return path


def _vector(path, where, value, n) -> tuple[float, ...]:
    if not isinstance(value, list | tuple) or len(value) != n:
        raise InputFileError(path, f"{where} must be a list of {n} numbers, got {value!r}")
    try:
        out = tuple(float(v) for v in value)
    except (TypeError, ValueError):
        raise InputFileError(path, f"{where} must be a list of {n} numbers, got {value!r}") from None
    if not all(math.isfinite(v) for v in out):
        raise InputFileError(path, f"{where} holds NaN or infinite values: {value!r}")
    return out


def load_scene(path: str | Path) -> SceneSpec:
    """Read and validate a ``scene.json``; every problem is an :class:`InputFileError` naming the file."""
    path = resolve_scene_path(path)
    doc = read_json_document(path, SCENE_FORMAT_VERSION)
    unknown = set(doc) - _TOP_KEYS
    if unknown:
        raise InputFileError(path, f"unknown top-level key(s) {sorted(unknown)}; allowed: {sorted(_TOP_KEYS)}")
    objects = doc.get("objects")
    if not isinstance(objects, list) or not objects:
        raise InputFileError(path, "'objects' must be a non-empty list")
    root = path.parent
    out, names = [], set()
    for i, o in enumerate(objects):
        where = f"objects[{i}]"
        if not isinstance(o, dict):
            raise InputFileError(path, f"{where} must be a JSON object")
        unknown = set(o) - _OBJECT_KEYS
        if unknown:
            raise InputFileError(path, f"{where}: unknown key(s) {sorted(unknown)}; allowed: {sorted(_OBJECT_KEYS)}")
        for key in ("urdf", "position"):
            if key not in o:
                raise InputFileError(path, f"{where}: missing required key {key!r}")
        urdf = Path(o["urdf"])
        urdf = urdf if urdf.is_absolute() else (root / urdf)
        if not urdf.is_file():
            raise InputFileError(path, f"{where}: URDF file {o['urdf']!r} not found (looked at {urdf})")
        pos = _vector(path, f"{where}.position", o["position"], 3)
        quat = _vector(path, f"{where}.orientation_xyzw", o.get("orientation_xyzw", [0, 0, 0, 1]), 4)
        qn = float(np.linalg.norm(quat))
        if qn < 1e-6:
            raise InputFileError(path, f"{where}.orientation_xyzw is a zero quaternion")
        quat = tuple(q / qn for q in quat)
        scale = o.get("scale", 1.0)
        if not isinstance(scale, int | float) or not math.isfinite(scale) or scale <= 0:
            raise InputFileError(path, f"{where}.scale must be a positive number, got {scale!r}")
        name = str(o.get("name") or f"{urdf.stem}_{i}")
        if name in names:
            raise InputFileError(path, f"{where}: duplicate object name {name!r}")
        names.add(name)
        fixed = o.get("fixed_base", True)
        if not isinstance(fixed, bool):
            raise InputFileError(path, f"{where}.fixed_base must be true or false")
        out.append(SceneObject(urdf.resolve(), pos, quat, float(scale), name, str(o.get("category", "unknown")),
                               fixed))
    meta = doc.get("meta", {})
    if not isinstance(meta, dict):
        raise InputFileError(path, "'meta' must be a JSON object")
    return SceneSpec(out, str(doc.get("name", path.parent.name)), meta, path)
