"""The articulated scene the system builds: discovered parts with their joints, segments and ranges.

Everything is in the world frame (z up), metres and radians. A part's joint follows
:mod:`houseditto.conventions`: unit ``axis`` oriented so that *opening* (the motion the robot
observed) is a positive state; ``pivot`` is the axis point closest to the part's centre (revolute) or
the part's centre (prismatic); ``range`` = ``[lower, upper]`` of states observed, relative to the
scanned state (0). ``segment_xyz`` are the part's observed points in the scanned state,
``opened_xyz`` its points as last observed, at the state ``opened_state``.

Saved as ``articulation.json`` (schema below, ``format_version``) and ``segments.npz`` (per part
``part_<id>`` (segment) and ``opened_<id>`` arrays (N, 3) float32, metres, world frame) and
``static.npz`` (the scan without the parts: ``xyz``, ``rgb``).

``articulation.json``::

    {"format_version": 1, "units": {"length": "m", "angle": "rad"}, "frame": "world, z up",
     "source": ..., "parts": [{"id", "object_id", "joint_type", "axis", "pivot", "range",
       "at_limit", "source", "segment_points", "centre", "extent", "rounds",
       "interactions": [{"point", "normal", "direction", "contact_before", "contact_after",
                         "state", "joint_type", "axis", "pivot", "source"}]}],
     "stats": {...}}
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from houseditto.conventions import JOINT_TYPES
from houseditto.errors import InputFileError
from houseditto.io_utils import atomic_save_npz, atomic_write_json, read_json_document

ARTICULATION_FORMAT_VERSION = 1
JSON_DECIMALS = 6
"""Decimals kept in ``articulation.json`` (µm, µrad): far below any sensor's resolution, and the file diffs stably."""
UNKNOWN_ARC_TILT_DEG = 90.0
"""The arc tilt of an interaction read from a file that kept only whether its contact swept an arc
(``swept_arc``, before the tilt was kept): a hinge by its arc, an axis the arc does not pin."""


def _vec(v) -> list[float]:
    return [round(float(x), JSON_DECIMALS) for x in v]


@dataclass
class InteractionRecord:
    """One pull of a part and what was estimated from it (world frame; ``state`` rad or m;
    ``arc_tilt_deg``: as :attr:`~houseditto.types.JointEstimate.arc_tilt_deg`)."""

    point: np.ndarray
    normal: np.ndarray
    direction: np.ndarray
    contact_before: np.ndarray
    contact_after: np.ndarray
    state: float
    joint_type: str
    axis: np.ndarray
    pivot: np.ndarray
    source: str
    arc_tilt_deg: float | None = None

    @property
    def swept_arc(self) -> bool:
        """The gripper's contact turned about one line: the part is a hinge."""
        return self.arc_tilt_deg is not None

    def to_dict(self) -> dict:
        d = {k: getattr(self, k) for k in self.__dataclass_fields__}
        for k in ("point", "normal", "direction", "contact_before", "contact_after", "axis", "pivot"):
            d[k] = _vec(d[k])
        d["state"] = round(float(self.state), JSON_DECIMALS)
        if self.arc_tilt_deg is not None:
            d["arc_tilt_deg"] = round(float(self.arc_tilt_deg), JSON_DECIMALS)
        return d

    @classmethod
    def from_dict(cls, d: dict) -> InteractionRecord:
        d = dict(d)
        if "swept_arc" in d:  # files written before the arc's tilt was kept: an arc of unknown tilt
            d["arc_tilt_deg"] = UNKNOWN_ARC_TILT_DEG if d.pop("swept_arc") else None
        for k in ("point", "normal", "direction", "contact_before", "contact_after", "axis", "pivot"):
            d[k] = np.asarray(d[k], dtype=np.float64)
        return cls(**d)


@dataclass
class DiscoveredPart:
    id: int
    joint_type: str
    axis: np.ndarray
    pivot: np.ndarray
    range: tuple[float, float]
    segment_xyz: np.ndarray
    opened_xyz: np.ndarray
    opened_state: float
    source: str
    at_limit: bool = False
    rounds: int = 1
    object_id: int = -1
    interactions: list[InteractionRecord] = field(default_factory=list)
    seen_extents: tuple = ()
    """How far the looks the segment came from saw around it: ``(lo (3,), hi (3,))`` per look (world
    frame, m; :func:`seen_extent`); empty when unknown (a loaded model)."""

    @property
    def centre(self) -> np.ndarray:
        return self.segment_xyz.mean(axis=0).astype(np.float64)

    def to_dict(self) -> dict:
        lo, hi = self.segment_xyz.min(axis=0), self.segment_xyz.max(axis=0)
        return {"id": self.id, "object_id": self.object_id, "joint_type": self.joint_type,
                "axis": _vec(self.axis), "pivot": _vec(self.pivot), "range": _vec(self.range),
                "opened_state": round(float(self.opened_state), JSON_DECIMALS),
                "at_limit": bool(self.at_limit), "source": self.source, "rounds": self.rounds,
                "segment_points": len(self.segment_xyz), "centre": _vec(self.centre), "extent": _vec(hi - lo),
                "interactions": [r.to_dict() for r in self.interactions]}


@dataclass
class SceneModel:
    """Discovered parts plus the static scan they live in (``static_xyz``/``static_rgb`` (M, 3))."""

    parts: list[DiscoveredPart]
    static_xyz: np.ndarray
    static_rgb: np.ndarray
    source: str
    stats: dict = field(default_factory=dict)

    def save(self, out_dir: str | Path) -> Path:
        """Write ``articulation.json`` + ``segments.npz`` (+ ``static.npz``) atomically; returns the json."""
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        arrays = {}
        for p in self.parts:
            arrays[f"part_{p.id}"] = p.segment_xyz.astype(np.float32)
            arrays[f"opened_{p.id}"] = p.opened_xyz.astype(np.float32)
        atomic_save_npz(out / "segments.npz", **arrays, format_version=np.array(1))
        atomic_save_npz(out / "static.npz", xyz=self.static_xyz.astype(np.float32),
                        rgb=self.static_rgb.astype(np.float32), format_version=np.array(1))
        doc = {"format_version": ARTICULATION_FORMAT_VERSION, "units": {"length": "m", "angle": "rad"},
               "frame": "world, z up; states relative to the scanned state", "source": self.source,
               "parts": [p.to_dict() for p in self.parts], "stats": self.stats}
        atomic_write_json(out / "articulation.json", doc)
        return out / "articulation.json"

    @classmethod
    def load(cls, path: str | Path) -> SceneModel:
        """Read ``articulation.json`` and the arrays beside it; bad files raise :class:`InputFileError`."""
        path = Path(path)
        if path.is_dir():
            path = path / "articulation.json"
        doc = read_json_document(path, ARTICULATION_FORMAT_VERSION)
        try:
            with np.load(path.parent / "segments.npz") as seg, np.load(path.parent / "static.npz") as st:
                segments = {k: seg[k] for k in seg.files}
                static_xyz, static_rgb = st["xyz"], st["rgb"]
        except (FileNotFoundError, KeyError) as exc:
            raise InputFileError(path.parent, f"segments.npz / static.npz missing or incomplete ({exc})") from None
        parts = []
        for d in doc["parts"]:
            if d["joint_type"] not in JOINT_TYPES:
                raise InputFileError(path, f"part {d['id']}: unknown joint type {d['joint_type']!r}")
            parts.append(DiscoveredPart(
                d["id"], d["joint_type"], np.asarray(d["axis"]), np.asarray(d["pivot"]), tuple(d["range"]),
                segments[f"part_{d['id']}"], segments[f"opened_{d['id']}"], d["opened_state"], d["source"],
                d["at_limit"], d["rounds"], d["object_id"],
                [InteractionRecord.from_dict(r) for r in d["interactions"]]))
        return cls(parts, static_xyz, static_rgb, doc["source"], doc.get("stats", {}))


def seen_extent(look_xyz: np.ndarray, segment_xyz: np.ndarray, widen_m: float) -> tuple[np.ndarray, np.ndarray]:
    """How far a look (N, 3) saw around a segment (M, 3) cut from it: ``(lo, hi)`` (3,) each, along
    every world axis ``k`` the extremes of the look's points in the segment's column along ``k``
    (within its extent, widened by ``widen_m``, in the other two axes). A segment that ends where its
    column ends ends where the look stopped seeing — its crop or its cameras' view — not at an edge
    beside which the look saw something else."""
    look = np.asarray(look_xyz, np.float64)
    seg_lo, seg_hi = segment_xyz.min(axis=0) - widen_m, segment_xyz.max(axis=0) + widen_m
    inside = (look >= seg_lo) & (look <= seg_hi)
    lo, hi = segment_xyz.min(axis=0).astype(np.float64), segment_xyz.max(axis=0).astype(np.float64)
    for k in range(look.shape[1]):
        column = look[np.all(np.delete(inside, k, axis=1), axis=1), k]
        if len(column):
            lo[k], hi[k] = min(lo[k], column.min()), max(hi[k], column.max())
    return lo, hi


def near_segments(points: np.ndarray, parts: list[DiscoveredPart], radius_m: float) -> np.ndarray:
    """(len(points),) bool: within ``radius_m`` of some part's segment (world frame)."""
    from scipy.spatial import cKDTree

    near = np.zeros(len(points), bool)
    for p in parts:
        near |= cKDTree(p.segment_xyz).query(points, distance_upper_bound=radius_m)[0] <= radius_m
    return near


def group_objects(parts: list[DiscoveredPart], gap_m: float) -> None:
    """Set ``object_id`` in place: parts whose segment boxes come within ``gap_m`` share an object
    (single linkage), numbered in order of their first part."""
    boxes = [(p.segment_xyz.min(axis=0), p.segment_xyz.max(axis=0)) for p in parts]
    root = list(range(len(parts)))

    def find(i: int) -> int:
        while root[i] != i:
            root[i] = root[root[i]]
            i = root[i]
        return i

    for i in range(len(parts)):
        for j in range(i + 1, len(parts)):
            gap = np.maximum(0.0, np.maximum(boxes[i][0] - boxes[j][1], boxes[j][0] - boxes[i][1]))
            if np.linalg.norm(gap) <= gap_m:
                root[find(j)] = find(i)
    ids: dict[int, int] = {}
    for i, p in enumerate(parts):
        p.object_id = ids.setdefault(find(i), len(ids))
