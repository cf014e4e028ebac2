"""Articulation metrics for one estimate against ground truth (units: degrees, metres).

* ``iou``: mobile-segmentation IoU over the points of both observation clouds.
* ``axis_deg``: sign-invariant axis angle error.
* ``pos_line_m``: revolute line-to-line distance (Ditto's measure); ``pos_part_m``: distance from the
  point of the true axis nearest the part's centre to the predicted line (what a user sees).
* ``state_err``: |predicted − true| state change, degrees (revolute) or metres (prismatic), compared
  in the canonical sign (axis flipped so the true change is positive); only when the type is right.
* ``type_ok``: joint type correct.
"""

from __future__ import annotations

import numpy as np

from houseditto.conventions import REVOLUTE, axis_angle_error, axis_position_error_at_part, line_line_distance
from houseditto.types import JointEstimate


def iou(pred: np.ndarray, true: np.ndarray) -> float:
    pred, true = np.asarray(pred, bool), np.asarray(true, bool)
    union = (pred | true).sum()
    return float((pred & true).sum() / union) if union else 1.0


def joint_errors(est: JointEstimate, joint_type: str, axis, pivot, state: float, part_centre,
                 mobile_before, mobile_after) -> dict:
    """All metrics of one estimate; ``axis``/``pivot``/``state`` are the truth (any sign convention)."""
    axis = np.asarray(axis, dtype=np.float64)
    if state < 0:
        axis, state = -axis, -state
    aligned = est.axis if np.dot(est.axis, axis) >= 0 else -est.axis
    pred_state = est.state if np.dot(est.axis, axis) >= 0 else -est.state
    out = {
        "iou": iou(np.concatenate([est.mobile_before, est.mobile_after]),
                   np.concatenate([mobile_before, mobile_after])),
        "axis_deg": float(np.rad2deg(axis_angle_error(est.axis, axis))),
        "type_ok": est.joint_type == joint_type,
        "joint_type": joint_type,
        "source": est.source,
    }
    if joint_type == REVOLUTE:
        out["pos_line_m"] = line_line_distance(pivot, axis, est.pivot, aligned)
        out["pos_part_m"] = axis_position_error_at_part(part_centre, pivot, axis, est.pivot, aligned)
    if est.joint_type == joint_type:  # a state in the other type's unit is no state error (type_ok counts it)
        out["state_err"] = float(np.rad2deg(abs(pred_state - state)) if joint_type == REVOLUTE
                                 else abs(pred_state - state))
    return out


def summarise(rows: list[dict]) -> dict:
    """Mean IoU, median/mean errors per joint type, type accuracy."""
    out = {"n": len(rows)}
    if not rows:
        return out
    ious = [r["iou"] for r in rows if "iou" in r]  # scene-level part matches carry no IoU
    if ious:
        out["iou"] = float(np.mean(ious))
    out["type_acc"] = float(np.mean([r["type_ok"] for r in rows]))
    for jt in ("revolute", "prismatic"):
        sub = [r for r in rows if r["joint_type"] == jt]
        out[f"{jt}_n"] = len(sub)
        if not sub:
            continue
        for key in ("axis_deg", "state_err", "pos_part_m", "pos_line_m"):
            vals = [r[key] for r in sub if key in r]
            if vals:
                out[f"{jt}_{key}_mean"] = float(np.mean(vals))
                out[f"{jt}_{key}_median"] = float(np.median(vals))
    return out
