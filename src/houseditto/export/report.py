"""The run's summary (``summary.json``) and a short human report (``report.md``).

Angles print in degrees, lengths in metres. With ground truth (a simulated scene), the summary
compares every true movable part with what was found (:mod:`houseditto.eval.scene_match`).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from houseditto.conventions import REVOLUTE
from houseditto.io_utils import atomic_write_text


def _mean(rows, key, jt):
    vals = [r[key] for r in rows if r["joint_type"] == jt and key in r]
    return float(np.mean(vals)) if vals else float("nan")


def summary_of(model, evaluation: dict | None) -> dict:
    st = model.stats
    head = {"parts found": len(model.parts), "objects": len({p.object_id for p in model.parts})}
    if "hotspots_tried" in st:
        head["hotspots tried"] = st["hotspots_tried"]
        head["interaction precision"] = round(st["interaction_precision"], 3)
    if "recorded_interactions" in st:
        head["recorded interactions"] = st["recorded_interactions"]
    out = {"headline": head, "stats": st}
    if evaluation is not None:
        rows = evaluation["rows"]
        head["true movable parts"] = evaluation["true_parts"]
        head["recall (true parts found)"] = round(evaluation["discovery_recall"], 3)
        head["discovery precision"] = round(evaluation["discovery_precision"], 3)
        for jt in ("revolute", "prismatic"):
            head[f"{jt} axis error mean (deg)"] = round(_mean(rows, "axis_deg", jt), 2)
        head["revolute position error at part mean (m)"] = round(_mean(rows, "pos_part_m", REVOLUTE), 4)
        head["joint type accuracy"] = round(float(np.mean([r["type_ok"] for r in rows])), 3) if rows else float("nan")
        out["evaluation"] = {k: v for k, v in evaluation.items() if k != "matches"}
        out["evaluation"]["matches"] = evaluation["matches"]
    return out


def _part_rows(model) -> list[str]:
    from houseditto.export.labels import label_text, part_label

    lines = ["| part | label | object | joint | axis (world) | pivot (m) | observed range | rounds | source "
             "| at limit |", "|---|---|---|---|---|---|---|---|---|---|"]
    for p in model.parts:
        unit = "deg" if p.joint_type == REVOLUTE else "m"
        rng = np.rad2deg(p.range) if p.joint_type == REVOLUTE else np.asarray(p.range)
        lines.append(f"| {p.id} | {label_text(part_label(p))} | {p.object_id} | {p.joint_type} | "
                     f"{np.round(p.axis, 3).tolist()} | "
                     f"{np.round(p.pivot, 3).tolist()} | {rng[0]:.2f} – {rng[1]:.2f} {unit} | {p.rounds} | "
                     f"{p.source} | {'yes' if p.at_limit else 'no'} |")
    return lines


def truth_table(evaluation: dict) -> list[str]:
    """One row per true movable part: found or not, and its errors."""
    by_truth = {r["truth"]: r for r in evaluation["rows"]}
    lines = ["| true part | type | found as | axis err (deg) | pos err at part (m) |", "|---|---|---|---|---|"]
    for i, j in enumerate(evaluation["truth_parts"]):
        r = by_truth.get(i)
        if r is None:
            lines.append(f"| {j['name']} | {j['joint_type']} | — | | |")
            continue
        pos = f"{r['pos_part_m']:.3f}" if "pos_part_m" in r else ""
        lines.append(f"| {j['name']} | {j['joint_type']} | part {r['part']} | {r['axis_deg']:.2f} | {pos} |")
    return lines


def write_report(path: str | Path, name: str, model, summary: dict, evaluation: dict | None) -> None:
    lines = [f"# houseditto: {name}", "", "Units: metres, degrees; world frame, z up. Files: `articulation.json` "
             "(parts, joints, ranges), `scene.urdf` (digital twin: static collision boxes, parts as jointed boxes), "
             "`static.ply` / `parts/*.ply` (point clouds), `viewer.html` (open offline).", ""]
    lines += [f"- {k}: {v}" for k, v in summary["headline"].items()]
    timings = model.stats.get("timings_s", {})
    if timings:
        lines.append("- timings (s): " + ", ".join(f"{k[:-2]} {v}" for k, v in timings.items()))
    lines += ["", "## Discovered parts", "", *_part_rows(model)]
    if evaluation is not None:
        lines += ["", "## Against ground truth", "", *truth_table(evaluation)]
    atomic_write_text(path, "\n".join(lines) + "\n")
