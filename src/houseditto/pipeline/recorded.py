"""Interactions recorded without a robot (a person's hand, a teleoperated arm) on a real scan.

``DIR/interactions.json`` lists them (all coordinates in the scan's frame, metres)::

    {"format_version": 1, "up": "z",
     "interactions": [{"before": "000_before.ply", "after": "000_after.ply",
                       "contact_before": [x, y, z], "contact_after": [x, y, z]}, ...]}

``before``/``after``: partial clouds of the object around the contact, before and after it was
moved (PLY, PCD or NPZ; paths relative to ``DIR``); ``contact_*``: where the hand touched the part
and where that point ended up; optional ``eyes_before``/``eyes_after``: the positions ([[x, y, z],
...]) of the cameras each cloud was fused from — with them the geometric stage also uses where the
cameras saw empty space (a part pulled out of view is still segmented whole); optional
``contact_path``: the contact's positions along the way ([[x, y, z], ...], the hand's trajectory) —
with it a hinge's axis is taken from the arc the hand swept when the clouds leave it tilted. Any
other key is an error. ``up`` ("z" or "y")
must match the scan's. Each interaction is estimated like a robot's (network + geometric stage);
interactions of the same part merge.
"""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np

from houseditto.pipeline.loop.config import ExploreConfig
from houseditto.pipeline.scene_model import DiscoveredPart
from houseditto.robot import Interaction, Observation

RECORDED_FORMAT_VERSION = 1
log = logging.getLogger("houseditto")


_RECORD_KEYS = ("before", "after", "contact_before", "contact_after")
_OPTIONAL_RECORD_KEYS = ("eyes_before", "eyes_after", "contact_path")


def _points(path: Path, value, what: str, up: str, single: bool = False) -> np.ndarray:
    """``value`` as (M, 3) finite points (``single``: exactly one point, (3,)), turned z up."""
    from houseditto.io_utils import as_points, as_vec3
    from houseditto.scan_io import to_z_up

    pts = to_z_up(as_vec3(value, path, what)[None] if single else as_points(value, path, what), up)
    return pts[0] if single else pts


def load_interactions(folder: str | Path, frame=None) -> list[Interaction]:
    """Read ``folder/interactions.json`` and the clouds it names; problems raise
    :class:`~houseditto.errors.InputFileError` (an unknown key too: a typo must not silently drop
    what it names). ``frame`` (a :class:`~houseditto.scan_io.frame.InputFrame`, the scan's): clouds,
    contacts, camera positions and the contact's path are mapped into its world frame (units fixed,
    floor level at z = 0)."""
    from houseditto.io_utils import as_list, as_str, read_json_document, require_keys
    from houseditto.scan_io import read_cloud_file

    folder = Path(folder)
    path = folder / "interactions.json" if folder.is_dir() else folder
    doc = read_json_document(path, RECORDED_FORMAT_VERSION, "no such file (expected DIR/interactions.json)")
    require_keys(doc, path, required=("format_version", "interactions"), optional=("up",))
    up = as_str(doc.get("up", "z"), path, "up", choices=("z", "y"))
    recs = as_list(doc["interactions"], path, "'interactions'", nonempty=True)
    out = []
    for i, rec in enumerate(recs):
        where = f"interaction {i}"
        require_keys(rec, path, required=_RECORD_KEYS, optional=_OPTIONAL_RECORD_KEYS, where=where)
        seen = []
        for key in ("before", "after"):
            cloud = read_cloud_file(path.parent / as_str(rec[key], path, f"{where}: {key}", nonempty=True), up)
            eyes = rec.get(f"eyes_{key}")
            seen.append(Observation(cloud, None if eyes is None else _points(path, eyes, f"{where}: eyes_{key}", up)))
        c0, c1 = (_points(path, rec[k], f"{where}: {k}", up, single=True) for k in ("contact_before", "contact_after"))
        trail = rec.get("contact_path")
        trail = None if trail is None else _points(path, trail, f"{where}: contact_path", up)
        out.append(Interaction(*seen, c0, c1, trail))
    return out if frame is None else [_to_world(rec, frame) for rec in out]


def _to_world(rec: Interaction, frame) -> Interaction:
    from houseditto.types import PointCloud

    def obs(o: Observation) -> Observation:
        eyes = None if o.eyes is None else frame.to_world(o.eyes)
        return Observation(PointCloud(frame.to_world(o.cloud.xyz), o.cloud.rgb), eyes)

    trail = None if rec.contact_path is None else frame.to_world(rec.contact_path)
    return Interaction(obs(rec.before), obs(rec.after), frame.to_world(rec.contact_before[None])[0],
                       frame.to_world(rec.contact_after[None])[0], trail)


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
