"""Scene-level evaluation: discovered parts against the simulator's ground-truth joints.

A discovered part is matched to the ground-truth part most of its segment lies on: each segment
point takes the ground-truth label of its nearest scan point (within ``max_m``); the part matches
when one label holds ≥ ``min_share`` of them. Several discovered parts on one true part count once
for recall (the extra ones are duplicates, not hits, for precision). Errors are computed for every
matched part: joint type, axis angle (degrees, sign-invariant), and for revolute parts the axis
position error at the part and line to line (metres; also divided by the object's bbox diagonal).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from houseditto.conventions import REVOLUTE, axis_angle_error, axis_position_error_at_part, line_line_distance


@dataclass(frozen=True)
class MatchConfig:
    max_m: float = 0.03
    min_share: float = 0.5


def match_parts(parts, scan_xyz: np.ndarray, scan_part_index: np.ndarray,
                cfg: MatchConfig = MatchConfig()) -> list[int]:
    """For each discovered part, the index of its ground-truth joint (−1: none)."""
    from scipy.spatial import cKDTree

    tree = cKDTree(scan_xyz)
    out = []
    for p in parts:
        d, idx = tree.query(p.segment_xyz, distance_upper_bound=cfg.max_m)
        labels = np.where(np.isfinite(d), scan_part_index[np.minimum(idx, len(scan_xyz) - 1)], -1)
        labels = labels[labels >= 0]
        if len(labels) == 0:
            out.append(-1)
            continue
        values, counts = np.unique(labels, return_counts=True)
        best = int(np.argmax(counts))
        out.append(int(values[best]) if counts[best] >= cfg.min_share * len(p.segment_xyz) else -1)
    return out


def object_diagonals(joints, scan_xyz, scan_object_index) -> dict[int, float]:
    """Bounding-box diagonal (m) of each object holding a joint, from its scan points."""
    out = {}
    for j in joints:
        if j.object_index in out:
            continue
        pts = scan_xyz[scan_object_index == j.object_index]
        out[j.object_index] = float(np.linalg.norm(pts.max(0) - pts.min(0))) if len(pts) else float("nan")
    return out


def part_errors(part, joint, diagonal: float) -> dict:
    """Errors of one discovered part against its matched ground-truth joint."""
    row = {"joint_type": joint.joint_type, "category": joint.category, "type_ok": part.joint_type == joint.joint_type,
           "axis_deg": float(np.rad2deg(axis_angle_error(part.axis, joint.axis))), "name": joint.name}
    if joint.joint_type == REVOLUTE:
        row["pos_part_m"] = axis_position_error_at_part(joint.part_centre, joint.pivot, joint.axis, part.pivot,
                                                        part.axis)
        row["pos_line_m"] = line_line_distance(joint.pivot, joint.axis, part.pivot, part.axis)
        row["pos_part_norm"] = row["pos_part_m"] / diagonal if diagonal > 0 else float("nan")
        row["pos_line_norm"] = row["pos_line_m"] / diagonal if diagonal > 0 else float("nan")
    return row


def evaluate_scene(parts, scan_xyz, truth, cfg: MatchConfig = MatchConfig()) -> dict:
    """Matches, per-part errors and part-discovery precision / recall for one scene.

    ``truth``: the scan's :class:`~houseditto.types.PointTruth` (with its ``joints``).
    """
    matches = match_parts(parts, scan_xyz, truth.part_index, cfg)
    diag = object_diagonals(truth.joints, scan_xyz, truth.object_index)
    rows, seen = [], set()
    for p, m in zip(parts, matches):
        if m < 0 or m in seen:
            continue
        seen.add(m)
        j = truth.joints[m]
        rows.append({"part": p.id, "truth": m, **part_errors(p, j, diag[j.object_index])})
    n_true = len(truth.joints)
    truth_parts = [{"name": j.name, "joint_type": j.joint_type, "category": j.category} for j in truth.joints]
    return {"matches": matches, "rows": rows, "found": sorted(seen), "true_parts": n_true, "truth_parts": truth_parts,
            "predicted_parts": len(parts),
            "discovery_precision": len(seen) / len(parts) if parts else float("nan"),
            "discovery_recall": len(seen) / n_true if n_true else float("nan")}
