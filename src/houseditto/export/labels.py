"""What a discovered part is — door, drawer, lid, flap or sliding panel — from its joint and shape.

A pure function of a :class:`~houseditto.pipeline.scene_model.DiscoveredPart` (world frame, z up,
metres): the joint's type and unit ``axis``, its ``pivot``, and the front's normal (the thinnest
principal axis of the segment's points, :func:`houseditto.export.boxes.oriented_box`).

- revolute, axis within ``tilt_deg`` of vertical → ``door`` (cabinet, fridge, room door);
- revolute, axis within ``tilt_deg`` of horizontal: a horizontal panel → ``lid`` (chest, toilet);
  an upright panel hinged in its upper half → ``lid`` (opens up, a top-hinged flap), hinged in its
  lower half → ``flap`` (opens down: oven, dishwasher, drop-front);
- prismatic along the front's normal (within 45°) → ``drawer``; in the front's plane →
  ``sliding_panel`` (wardrobe, sliding door); a segment with no clear front (no axis at most half
  as spread as the next) → ``drawer`` when the motion is horizontal, else ``sliding_panel``;
- anything else (an oblique hinge) → ``part``.

Used for the twin's URDF link names and comments and the PLY file names; :func:`label_text` gives the
words for viewers and reports.
"""

from __future__ import annotations

import numpy as np

from houseditto.conventions import REVOLUTE

DOOR, DRAWER, LID, FLAP, SLIDING_PANEL, PART = "door", "drawer", "lid", "flap", "sliding_panel", "part"
LABELS = (DOOR, DRAWER, LID, FLAP, SLIDING_PANEL, PART)


def front_normal(xyz: np.ndarray) -> tuple[np.ndarray, float]:
    """(unit normal (3,) of the segment's thinnest principal axis, flatness = thinnest extent / middle
    extent (0 for a perfect plate, 1 for no clear front))."""
    from houseditto.export.boxes import oriented_box

    _, rot, size = oriented_box(xyz, min_thickness_m=1e-6)
    order = np.argsort(size)
    return rot[:, order[0]], float(size[order[0]] / max(size[order[1]], 1e-9))


def part_label(part, tilt_deg: float = 30.0) -> str:
    """One of :data:`LABELS` for the part (see the module docstring)."""
    axis = np.asarray(part.axis, dtype=np.float64)
    axis = axis / max(np.linalg.norm(axis), 1e-12)
    vertical = abs(axis[2])
    xyz = np.asarray(part.segment_xyz, dtype=np.float64)
    if len(xyz) < 3:
        return PART
    normal, flatness = front_normal(xyz)
    if part.joint_type == REVOLUTE:
        if vertical >= np.cos(np.deg2rad(tilt_deg)):
            return DOOR
        if vertical > np.sin(np.deg2rad(tilt_deg)):
            return PART
        if flatness <= 0.5 and abs(normal[2]) >= np.cos(np.deg2rad(45.0)):
            return LID
        z_lo, z_hi = np.percentile(xyz[:, 2], [2, 98])
        return LID if float(part.pivot[2]) >= (z_lo + z_hi) / 2.0 else FLAP
    if flatness > 0.5:
        return DRAWER if vertical < np.sin(np.deg2rad(tilt_deg)) else SLIDING_PANEL
    return DRAWER if abs(float(normal @ axis)) >= np.cos(np.deg2rad(45.0)) else SLIDING_PANEL


def label_text(label: str) -> str:
    """Words for a label: ``"sliding_panel"`` → ``"sliding panel"``."""
    return label.replace("_", " ")


def part_name(part, label: str | None = None) -> str:
    """File- and URDF-safe name of a part: ``part_07_door`` (id, two digits at least, and label)."""
    return f"part_{int(part.id):02d}_{label or part_label(part)}"


def part_labels(parts) -> dict[int, str]:
    """``{part id: label}`` for a list of parts (for viewers and reports)."""
    return {int(p.id): part_label(p) for p in parts}
