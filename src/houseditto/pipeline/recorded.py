"""Interactions recorded without a robot (a person's hand, a teleoperated arm) on a real scan.

``DIR/interactions.json`` lists them (all coordinates in the scan's frame, metres)::

    {"format_version": 1, "up": "z",
     "interactions": [{"before": "000_before.ply", "after": "000_after.ply",
                       "contact_before": [x, y, z], "contact_after": [x, y, z]}, ...]}

``before``/``after``: partial clouds of the object around the contact, before and after it was
moved (PLY, PCD or NPZ; paths relative to ``DIR``); ``contact_*``: where the hand touched the part
and where that point ended up; optional ``eyes_before``/``eyes_after``: the positions ([[x, y, z],
...]) of the cameras each cloud was fused from — with them the geometric stage also uses where the
cameras saw empty space (a part pulled out of view is still segmented whole). ``up`` ("z" or "y")
must match the scan's. Each interaction is estimated like a robot's (network + geometric stage);
interactions of the same part merge.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from houseditto.errors import InputFileError
from houseditto.types import PointCloud

RECORDED_FORMAT_VERSION = 1


@dataclass
class RecordedInteraction:
    before: PointCloud
    after: PointCloud
    contact_before: np.ndarray
    contact_after: np.ndarray


def _point(path: Path, i: int, rec: dict, key: str, up: str) -> np.ndarray:
    from houseditto.scan_io import to_z_up

    try:
        v = np.asarray(rec[key], dtype=np.float64)
    except KeyError:
        raise InputFileError(path, f"interaction {i}: missing {key!r}") from None
    except (TypeError, ValueError):
        raise InputFileError(path, f"interaction {i}: {key} must be 3 numbers") from None
    if v.shape != (3,) or not np.isfinite(v).all():
        raise InputFileError(path, f"interaction {i}: {key} must be 3 finite numbers, got {rec[key]!r}")
    return to_z_up(v[None], up)[0]


def _eyes(path: Path, i: int, rec: dict, key: str, up: str) -> np.ndarray | None:
    from houseditto.scan_io import to_z_up

    if key not in rec:
        return None
    try:
        v = np.asarray(rec[key], dtype=np.float64)
    except (TypeError, ValueError):
        v = np.zeros((0, 0))
    if v.ndim != 2 or v.shape[1:] != (3,) or len(v) == 0 or not np.isfinite(v).all():
        raise InputFileError(path, f"interaction {i}: {key} must be a non-empty list of [x, y, z] camera positions")
    return to_z_up(v, up)


def load_interactions(folder: str | Path) -> list[RecordedInteraction]:
    """Read ``folder/interactions.json`` and the clouds it names; problems raise :class:`InputFileError`."""
    from houseditto.io_utils import read_json_document
    from houseditto.scan_io import read_cloud_file

    folder = Path(folder)
    path = folder / "interactions.json" if folder.is_dir() else folder
    doc = read_json_document(path, RECORDED_FORMAT_VERSION, "no such file (expected DIR/interactions.json)")
    up = doc.get("up", "z")
    if up not in ("z", "y"):
        raise InputFileError(path, f"up must be 'z' or 'y', got {up!r}")
    recs = doc.get("interactions")
    if not isinstance(recs, list) or not recs:
        raise InputFileError(path, "'interactions' must be a non-empty list")
    out = []
    for i, rec in enumerate(recs):
        clouds = []
        for key in ("before", "after"):
            if key not in rec:
                raise InputFileError(path, f"interaction {i}: missing {key!r}")
            clouds.append(read_cloud_file(path.parent / rec[key], up))
            eyes = _eyes(path, i, rec, f"eyes_{key}", up)
            if eyes is not None:
                clouds[-1].meta["camera_eyes"] = eyes.tolist()
        out.append(RecordedInteraction(*clouds, _point(path, i, rec, "contact_before", up),
                                       _point(path, i, rec, "contact_after", up)))
    return out


def estimate_recorded(interactions: list[RecordedInteraction], estimator, merge_overlap: float = 0.3):
    """One :class:`DiscoveredPart` per moved part (interactions of one part merged)."""
    from houseditto.conventions import REVOLUTE, closest_point_on_line, unit
    from houseditto.pipeline.articulation import camera_eyes
    from houseditto.pipeline.explore import (
        ExploreConfig,
        consolidate,
        interaction_record,
        mobile_segment,
        orient_opening,
    )
    from houseditto.pipeline.scene_model import DiscoveredPart

    cfg = ExploreConfig(merge_overlap=merge_overlap)
    parts: list[DiscoveredPart] = []
    for rec in interactions:
        b, a = rec.before, rec.after
        est = orient_opening(estimator.estimate(b.xyz, b.rgb, a.xyz, a.rgb, rec.contact_before, rec.contact_after,
                                                rec.contact_before, eyes=camera_eyes(b, a)),
                             rec.contact_before, rec.contact_after)
        seg = mobile_segment(est, b.xyz, rec.contact_before)
        opened = a.xyz[est.mobile_after] if est.mobile_after.any() else seg
        centre = seg.mean(axis=0).astype(np.float64)
        pivot = closest_point_on_line(centre, est.pivot, est.axis) if est.joint_type == REVOLUTE else centre
        direction = unit(rec.contact_after - rec.contact_before + 1e-12)
        part = DiscoveredPart(len(parts), est.joint_type, unit(est.axis), pivot, (0.0, float(est.state)),
                              seg.astype(np.float32), opened.astype(np.float32), float(est.state), est.source,
                              interactions=[interaction_record(est, rec.contact_before, np.zeros(3), direction,
                                                                rec.contact_before, rec.contact_after)])
        parts.append(part)
    return consolidate(parts, cfg)[0]
