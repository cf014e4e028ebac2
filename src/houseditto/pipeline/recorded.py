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

import logging
from pathlib import Path

import numpy as np

from houseditto.errors import InputFileError
from houseditto.pipeline.loop.config import ExploreConfig
from houseditto.pipeline.scene_model import DiscoveredPart
from houseditto.robot import Interaction, Observation

RECORDED_FORMAT_VERSION = 1
log = logging.getLogger("houseditto")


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


def load_interactions(folder: str | Path, frame=None) -> list[Interaction]:
    """Read ``folder/interactions.json`` and the clouds it names; problems raise :class:`InputFileError`.
    ``frame`` (a :class:`~houseditto.scan_io.frame.InputFrame`, the scan's): clouds, contacts and
    camera positions are mapped into its world frame (units fixed, floor level at z = 0)."""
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
        seen = []
        for key in ("before", "after"):
            if key not in rec:
                raise InputFileError(path, f"interaction {i}: missing {key!r}")
            cloud = read_cloud_file(path.parent / rec[key], up)
            seen.append(Observation(cloud, _eyes(path, i, rec, f"eyes_{key}", up)))
        out.append(Interaction(*seen, _point(path, i, rec, "contact_before", up),
                               _point(path, i, rec, "contact_after", up)))
    return out if frame is None else [_to_world(rec, frame) for rec in out]


def _to_world(rec: Interaction, frame) -> Interaction:
    from houseditto.types import PointCloud

    def obs(o: Observation) -> Observation:
        eyes = None if o.eyes is None else frame.to_world(o.eyes)
        return Observation(PointCloud(frame.to_world(o.cloud.xyz), o.cloud.rgb), eyes)

    return Interaction(obs(rec.before), obs(rec.after), frame.to_world(rec.contact_before[None])[0],
                       frame.to_world(rec.contact_after[None])[0])


def estimate_recorded(interactions: list[Interaction], estimator, cfg: ExploreConfig) -> list[DiscoveredPart]:
    """One :class:`DiscoveredPart` per moved part: each interaction estimated like a robot's first
    round (grasped at its contact, pulled along the contact's motion), interactions of one part merged
    (:func:`~houseditto.pipeline.loop.partbook.consolidate` with ``cfg``'s merge rules)."""
    from houseditto.conventions import unit
    from houseditto.pipeline.loop import consolidate, estimate_round, part_from_rounds

    parts = []
    for i, rec in enumerate(interactions):
        direction = unit(rec.contact_after - rec.contact_before + 1e-12)
        first = estimate_round(estimator, rec, rec.contact_before, np.zeros(3), direction)
        part = part_from_rounds([first], len(parts), cfg)
        if part is None:
            log.warning("recorded interaction %d: nothing seen moved near its contact; no part", i)
            continue
        parts.append(part)
    return consolidate(parts, cfg)[0]
