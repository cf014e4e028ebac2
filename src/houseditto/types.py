"""Typed values at stage boundaries, with save/load and ``format_version``.

Arrays carry their shape, dtype, unit and frame in the docstrings. Everything under ``truth`` is
simulator ground truth, kept for training and evaluation only; the pipeline never reads it.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from enum import StrEnum
from pathlib import Path

import numpy as np

from houseditto.conventions import JOINT_TYPES, PRISMATIC
from houseditto.errors import InputFileError
from houseditto.io_utils import atomic_save_npz

CLOUD_FORMAT_VERSION = 1


@dataclass(frozen=True)
class JointSpec:
    """Ground truth of one movable joint, world frame.

    ``axis``: (3,) unit vector; ``pivot``: (3,) metres, the point of the axis closest to the part's
    centre at the state the record was made (any point of the axis for prismatic joints);
    ``lower``/``upper``: joint limits (rad or m); ``part_centre``: (3,) metres, centre of the child
    link's bounding box at that state; ``link_index``: PyBullet link index within its body.
    """

    name: str
    object_index: int
    object_name: str
    category: str
    joint_type: str
    axis: np.ndarray
    pivot: np.ndarray
    lower: float
    upper: float
    child_link: str
    link_index: int
    part_centre: np.ndarray

    def __post_init__(self):
        if self.joint_type not in JOINT_TYPES:
            raise ValueError(f"joint {self.name}: unknown joint type {self.joint_type!r}")

    @property
    def is_prismatic(self) -> bool:
        return self.joint_type == PRISMATIC

    def to_dict(self) -> dict:
        d = {k: getattr(self, k) for k in self.__dataclass_fields__}
        for k in ("axis", "pivot", "part_centre"):
            d[k] = [float(x) for x in d[k]]
        return d

    @classmethod
    def from_dict(cls, d: dict) -> JointSpec:
        d = dict(d)
        for k in ("axis", "pivot", "part_centre"):
            d[k] = np.asarray(d[k], dtype=np.float64)
        return cls(**d)


@dataclass
class PointTruth:
    """Per-point simulator truth of a cloud (evaluation and training only).

    ``object_index``: (N,) int32 index into the scene's objects; ``part_index``: (N,) int32 index into
    ``joints`` of the movable part the point lies on, -1 for static geometry; ``joints``: the scene's
    movable joints.
    """

    object_index: np.ndarray
    part_index: np.ndarray
    joints: list[JointSpec] = field(default_factory=list)

    @property
    def movable(self) -> np.ndarray:
        """(N,) bool: the point lies on a movable part."""
        return self.part_index >= 0

    def subset(self, idx) -> PointTruth:
        return PointTruth(self.object_index[idx], self.part_index[idx], self.joints)


@dataclass
class PointCloud:
    """A fused, voxel-downsampled point cloud.

    ``xyz``: (N, 3) float32, metres, world frame (z up); ``rgb``: (N, 3) float32 in [0, 1];
    ``truth``: optional per-point ground truth; ``meta``: JSON-serialisable facts about how it was made.
    """

    xyz: np.ndarray
    rgb: np.ndarray
    truth: PointTruth | None = None
    meta: dict = field(default_factory=dict)

    def __post_init__(self):
        self.xyz = np.asarray(self.xyz, dtype=np.float32).reshape(-1, 3)
        self.rgb = np.asarray(self.rgb, dtype=np.float32).reshape(-1, 3)
        if len(self.xyz) != len(self.rgb):
            raise ValueError(f"xyz has {len(self.xyz)} points but rgb has {len(self.rgb)}")

    def __len__(self) -> int:
        return len(self.xyz)

    @property
    def points6(self) -> np.ndarray:
        """(N, 6) float32 xyz + rgb, the network input layout."""
        return np.concatenate([self.xyz, self.rgb], axis=1)

    def subset(self, idx) -> PointCloud:
        truth = self.truth.subset(idx) if self.truth is not None else None
        return type(self)(self.xyz[idx], self.rgb[idx], truth, dict(self.meta))

    def save(self, path: str | Path) -> None:
        """Write a compressed ``.npz`` (atomic)."""
        arrays = {
            "format_version": np.array(CLOUD_FORMAT_VERSION),
            "kind": np.array(type(self).__name__),
            "xyz": self.xyz,
            "rgb": self.rgb,
            "meta_json": np.array(json.dumps(self.meta)),
        }
        if self.truth is not None:
            arrays["truth_object_index"] = self.truth.object_index.astype(np.int32)
            arrays["truth_part_index"] = self.truth.part_index.astype(np.int32)
            arrays["truth_joints_json"] = np.array(json.dumps([j.to_dict() for j in self.truth.joints]))
        atomic_save_npz(path, **arrays)

    @classmethod
    def load(cls, path: str | Path) -> PointCloud:
        """Read a cloud written by :meth:`save`; every problem of the file (not a zip, a bad CRC, a
        renamed ``.npy``, object or string arrays, a wrong shape or dtype, bad ``meta_json`` or truth)
        raises :class:`InputFileError`. Points with NaN or infinite coordinates are dropped (with
        their truth), counted in ``meta['dropped_nonfinite']`` and logged; coordinates beyond float32
        and colours outside [0, 1] are refused."""
        from houseditto.io_utils import (
            as_float32_array,
            as_int,
            as_str,
            as_unit_vector,
            as_vec3,
            checked_path,
            finite_points,
            is_file,
            parse_json,
            require_keys,
        )

        path = checked_path(path)
        if not is_file(path):
            raise InputFileError(path, "no such file")
        try:
            z = np.load(path, allow_pickle=False)
        except Exception as exc:
            raise InputFileError(path, f"not a readable .npz file ({exc.__class__.__name__})") from None
        if not isinstance(z, np.lib.npyio.NpzFile):
            raise InputFileError(path, "not a readable .npz file (a single array, not an archive)")

        def member(key: str, kinds: str, ndim: int) -> np.ndarray:
            try:
                a = z[key]
            except Exception as exc:
                raise InputFileError(path, f"array {key!r} cannot be read ({exc.__class__.__name__})") from None
            if a.dtype.kind not in kinds or a.ndim != ndim:
                raise InputFileError(path, f"array {key!r} is {a.dtype} of {a.ndim} dimensions; expected "
                                           f"{ndim} dimensions of kind {kinds!r}")
            return a

        def json_member(key: str, kind: type):
            doc = parse_json(member(key, "U", 0).item(), f"{path} [{key}]")
            if not isinstance(doc, kind):
                raise InputFileError(path, f"{key} must hold a JSON {kind.__name__}")
            return doc

        def limit(v, what: str) -> float:
            if type(v) not in (int, float) or v != v:
                raise InputFileError(path, f"{what} must be a number (±Infinity allowed), got {v!r}")
            return float(v)

        def joint(d, i: int) -> JointSpec:
            w = f"truth joint {i}"
            require_keys(d, path, required=list(JointSpec.__dataclass_fields__), where=w)
            lower, upper = limit(d["lower"], f"{w}.lower"), limit(d["upper"], f"{w}.upper")
            if lower > upper:
                raise InputFileError(path, f"{w}: lower {lower} > upper {upper}")
            return JointSpec(
                name=as_str(d["name"], path, f"{w}.name"), object_index=as_int(d["object_index"], path,
                f"{w}.object_index", minimum=0), object_name=as_str(d["object_name"], path, f"{w}.object_name"),
                category=as_str(d["category"], path, f"{w}.category"),
                joint_type=as_str(d["joint_type"], path, f"{w}.joint_type", choices=JOINT_TYPES),
                axis=as_unit_vector(d["axis"], path, f"{w}.axis", name="axis"),
                pivot=as_vec3(d["pivot"], path, f"{w}.pivot"), lower=lower, upper=upper,
                child_link=as_str(d["child_link"], path, f"{w}.child_link"),
                link_index=as_int(d["link_index"], path, f"{w}.link_index", minimum=-1),
                part_centre=as_vec3(d["part_centre"], path, f"{w}.part_centre"))

        with z:
            for key in ("format_version", "xyz", "rgb"):
                if key not in z.files:
                    raise InputFileError(path, f"missing array {key!r}; not a houseditto cloud")
            known = ("format_version", "kind", "xyz", "rgb", "meta_json", "truth_object_index", "truth_part_index",
                     "truth_joints_json")
            unknown = sorted(k for k in z.files if k not in known)
            if unknown:
                raise InputFileError(path, f"unknown array(s) {[k[:40] for k in unknown[:5]]}; allowed: {list(known)}")
            version = int(member("format_version", "iu", 0))
            if version != CLOUD_FORMAT_VERSION:
                raise InputFileError(path, f"format_version {version} is not supported")
            xyz, rgb = member("xyz", "fiu", 2), member("rgb", "f", 2)
            if xyz.shape[1:] != (3,) or rgb.shape != xyz.shape:
                raise InputFileError(path, f"xyz/rgb must be (N, 3), got {xyz.shape} and {rgb.shape}")
            if len(xyz) == 0:
                raise InputFileError(path, "the cloud is empty")
            meta = json_member("meta_json", dict) if "meta_json" in z.files else {}
            truth = None
            truth_keys = ("truth_object_index", "truth_part_index", "truth_joints_json")
            if any(k in z.files for k in truth_keys):
                if not all(k in z.files for k in truth_keys):
                    raise InputFileError(path, f"truth needs all of {list(truth_keys)}")
                docs = json_member("truth_joints_json", list)
                joints = [joint(d, i) for i, d in enumerate(docs)]
                obj, part = member("truth_object_index", "iu", 1), member("truth_part_index", "iu", 1)
                if len(obj) != len(xyz) or len(part) != len(xyz):
                    raise InputFileError(path, "truth arrays must have one entry per point")
                if obj.min() < 0 or part.min() < -1 or part.max() >= len(joints):
                    raise InputFileError(path, "truth indices out of range")
                truth = PointTruth(obj.astype(np.int32), part.astype(np.int32), joints)
        keep = finite_points(np.asarray(xyz, dtype=np.float64), path)
        dropped = int(len(keep) - keep.sum())
        xyz = as_float32_array(xyz[keep], path, "xyz")
        rgb = rgb[keep]
        if not np.isfinite(rgb).all() or rgb.min() < 0 or rgb.max() > 1:
            raise InputFileError(path, "rgb must lie in [0, 1] (NaN, negative or too large values found)")
        if dropped:
            truth = truth.subset(keep) if truth is not None else None
            prev = meta.get("dropped_nonfinite", 0)
            meta["dropped_nonfinite"] = dropped + (prev if type(prev) is int else 0)
        return cls(xyz, rgb, truth, meta)

class ScenePointCloud(PointCloud):
    """The scan of a whole scene (world frame); ``meta['viewpoints']`` lists the camera eyes used."""


@dataclass
class ObjectObservation:
    """Fused partial cloud of the surroundings of a hotspot, from front / left / right cameras.

    ``cloud``: world frame, cropped to a box of half-size ``meta['crop_half_extent_m']`` around
    ``centre`` (3,) metres; ``camera_eyes``: (V, 3) metres.
    """

    cloud: PointCloud
    centre: np.ndarray
    camera_eyes: np.ndarray


@dataclass(frozen=True)
class PullObservation:
    """What a robot observes of one pull (no simulator truth).

    ``contact_before`` / ``contact_after``: (3,) metres, world frame, the gripper's contact point;
    ``gripper_displacement_m``: straight-line distance between them; ``path_length_m``: distance the
    contact travelled; ``stalled``: the pull stopped because the contact stopped progressing;
    ``grasped``: a part was touched and linked at the contact point; ``contact_path``: (K, 3) metres,
    world frame, positions of the contact along the pull from ``contact_before`` to ``contact_after``,
    or None when not recorded.
    """

    grasped: bool
    contact_before: np.ndarray
    contact_after: np.ndarray
    gripper_displacement_m: float
    path_length_m: float
    stalled: bool
    steps: int
    contact_path: np.ndarray | None = None


@dataclass(frozen=True)
class PullTruth:
    """Simulator truth of one pull: state change of every movable joint (rad or m), by joint name."""

    joint_deltas: dict[str, float]
    touched_object: int
    touched_part: int

    def moved_joints(self, joints: list[JointSpec], rev_thresh: float, pri_thresh: float) -> list[int]:
        """Indices into ``joints`` of the parts that moved past the thresholds (rad, m)."""
        out = []
        for i, j in enumerate(joints):
            d = abs(self.joint_deltas.get(j.name, 0.0))
            if d > (pri_thresh if j.is_prismatic else rev_thresh):
                out.append(i)
        return out


@dataclass(frozen=True)
class PullResult:
    observed: PullObservation
    truth: PullTruth


class JointSource(StrEnum):
    """Which stage decided a joint (a ``str``: it is written as its value in ``articulation.json``)."""

    NETWORK = "network"
    """The articulation network's consensus; the geometric stage was off or found no usable fit."""
    GEOMETRY = "geometry"
    """An accepted geometric fit of the mobile points' rigid motion."""
    UNACCEPTED_FIT = "geometry, unaccepted"
    """A fit that failed acceptance yet explains more of the scene than the network's motion: its joint
    is kept, but refinement and merging do not count it as accepted."""


@dataclass(frozen=True)
class JointEstimate:
    """One interaction's articulation estimate, world frame.

    ``axis`` (3,) unit, pointing so that ``state`` (rad or m) is the observed change, ≥ 0;
    ``pivot`` (3,) m on the axis (revolute); ``mobile_before`` / ``mobile_after`` (N,) bool masks over
    the observation clouds; ``source``: which stage produced the joint ('network', 'geometry', or
    'geometry, unaccepted': a fit that failed acceptance but explains the observed change better
    than the network's motion);
    ``fit_rmse_m`` / ``fit_inlier_ratio``: the geometric fit's quality (NaN when not run);
    ``arc_tilt_deg``: when the gripper contact's path was a turn about one line (the part is a
    hinge), how far (deg) that arc's axis may be off the true hinge (the hand's noise over the arc's
    bow); None when it was not.
    """

    joint_type: str
    axis: np.ndarray
    pivot: np.ndarray
    state: float
    mobile_before: np.ndarray
    mobile_after: np.ndarray
    source: str
    type_confidence: float
    fit_rmse_m: float = float("nan")
    fit_inlier_ratio: float = float("nan")
    arc_tilt_deg: float | None = None

    @property
    def swept_arc(self) -> bool:
        """The gripper contact's path was a turn about one line: the part is a hinge."""
        return self.arc_tilt_deg is not None
