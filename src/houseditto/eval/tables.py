"""The paper's Tables I and II, the targets and the markdown report, from per-scene benchmark results
(:mod:`houseditto.eval.benchmark`): pure functions of the committed per-scene files."""

from __future__ import annotations

import numpy as np

from houseditto.conventions import MOVED_PRISMATIC_M
from houseditto.eval.metrics import summarise

PAPER_TABLE_I = {"3D AffordanceNet labels (paper)": (0.56, 0.23, 0.26, 0.03),
                 "ours w/o refinement (paper)": (0.66, 0.60, 0.72, 0.10),
                 "ours (paper)": (0.66, 0.60, 0.72, 0.55)}
PAPER_TABLE_II = {"ScrewNet-style (paper)": (0.34, 0.28, 46.19, 0.13),
                  "ours w/o refinement (paper)": (0.78, 0.04, 49.0, 0.06),
                  "ours w/o heatmaps (paper)": (0.78, 0.05, 31.0, 0.05),
                  "ours (paper)": (0.81, 0.04, 25.2, 0.04)}
"""The paper's numbers as printed (Table II: mobile IoU, prismatic and revolute axis errors, revolute
position error in units of the object's size). ``ours (paper)`` precision and prismatic coverage are
the w/o-refinement values, as refinement adds no hotspot tries."""


def coverage(openings: np.ndarray, kinds: list[str]) -> dict:
    """Fractions of parts opened: prismatic > 5 cm, revolute > 15° and > 30° (``openings`` rad or m)."""
    o, k = np.asarray(openings), np.asarray(kinds)
    pri, rev = o[k == "prismatic"], o[k == "revolute"]
    def frac(x) -> float:
        return float(np.mean(x)) if len(x) else float("nan")

    return {"prismatic": frac(pri > MOVED_PRISMATIC_M), "revolute_15": frac(rev > np.deg2rad(15)),
            "revolute_30": frac(rev > np.deg2rad(30)), "n_prismatic": len(pri), "n_revolute": len(rev)}


def tables(results: list[dict]) -> dict:
    """Table I, Table II and the per-category breakdown from per-scene results."""
    kinds = [p["joint_type"] for r in results for p in r["parts"]]
    cats = [p["category"] for r in results for p in r["parts"]]
    ours_open = {k: np.concatenate([r["ours"][k] for r in results]) if results else np.zeros(0)
                 for k in ("open_explore", "open_all")}
    ann_open = np.concatenate([r["annotation"]["opening"] for r in results]) if results else np.zeros(0)
    def prec(hits, tried) -> float:
        return hits / tried if tried else float("nan")

    ours_prec = prec(sum(r["ours"]["hits"] for r in results), sum(r["ours"]["tried"] for r in results))
    t1 = {"annotation-style affordance": {"precision": prec(sum(r["annotation"]["hits"] for r in results),
                                                            sum(r["annotation"]["tried"] for r in results)),
                                          **coverage(ann_open, kinds)},
          "ours w/o refinement": {"precision": ours_prec, **coverage(ours_open["open_explore"], kinds)},
          "ours": {"precision": ours_prec, **coverage(ours_open["open_all"], kinds)}}
    t2 = {}
    for name in ("ScrewNet-style", "ours w/o refinement", "ours w/o heatmaps", "classical geometric fit"):
        t2[name] = summarise([row for r in results for row in r["table2"][name]])
    final = [row for r in results for row in r["ours"]["match"]["rows"]]
    t2["ours"] = summarise(final)
    every = [row for r in results for row in r["table2"].get("ours, every round", [])]
    t2["ours"]["iou"] = summarise(every).get("iou", float("nan")) if every else float("nan")
    found = sum(len(r["ours"]["match"]["found"]) for r in results)
    predicted = sum(r["ours"]["match"]["predicted_parts"] for r in results)
    discovery = {"true_parts": len(kinds), "found": found, "predicted": predicted,
                 "recall": found / len(kinds) if kinds else float("nan"),
                 "precision": found / predicted if predicted else float("nan")}
    per_cat = {}
    for c in sorted(set(cats)):
        idx = [i for i, x in enumerate(cats) if x == c]
        sub_rows = [row for row in final if row["category"] == c]
        per_cat[c] = {"parts": len(idx), **coverage(ours_open["open_all"][idx], [kinds[i] for i in idx]),
                      **{k: v for k, v in summarise(sub_rows).items() if k.endswith("axis_deg_mean")
                         or k.endswith("pos_part_m_mean") or k == "n"}}
    return {"table1": t1, "table2": t2, "discovery": discovery, "per_category": per_cat}


TARGETS = [  # (label, table, method, key, target, higher is better, why a miss happens)
    ("hotspot precision", "table1", "ours", "precision", 0.80, True,
     "the loop tries every candidate the verifier keeps (score ≥ 0.5, up to 1000 per apartment), far "
     "down the map's tail, where look-alike static fronts and points near a hinge remain; the first 200 "
     "per val apartment reach 0.85 (`benchmarks/affordance_eval.py`)"),
    ("coverage prismatic", "table1", "ours", "prismatic", 0.90, True,
     "drawers whose hotspots lie on a neighbouring found part are skipped; sliding panels pulled "
     "backward do not move"),
    ("coverage revolute > 30°", "table1", "ours", "revolute_30", 0.80, True,
     "doors blocked by a neighbour or pulled close to the hinge open less than 30°"),
    ("mobile IoU", "table2", "ours", "iou", 0.90, True,
     "points of the part that only one cloud shows and whose place the other cloud's cameras could not "
     "see — a door's far edge swinging out of view, its hinge-side strip that barely moves — stay "
     "unexplained"),
    ("prismatic axis (°)", "table2", "ours", "prismatic_axis_deg_mean", 2.0, False,
     "a drawer pulled at a slant fits a slanted translation"),
    ("revolute axis (°)", "table2", "ours", "revolute_axis_deg_mean", 2.0, False,
     "a door seen from one side only can tilt its fitted hinge by a few degrees"),
    ("revolute pos @part (m)", "table2", "ours", "revolute_pos_part_m_mean", 0.03, False,
     "a tilted hinge fit moves the axis at the part"),
]
"""The issue's targets for the held-out test benchmark, each with the reason a miss happens."""

ABLATION_ORDER_PAPER = ("ours w/o refinement", "ours w/o heatmaps", "ScrewNet-style")
"""The paper's ranking on the revolute axis error (Table II: 25.2° full with refinement, 49.0° w/o
refinement, 31.0° w/o heatmaps, 46.19° ScrewNet-style — w/o refinement is its network alone)."""


def target_lines(t: dict) -> list[str]:
    """Markdown rows: each target, the value measured, met or missed by how much (and why)."""
    out = ["| target | goal | measured | status |", "|---|---|---|---|"]
    for label, table, method, key, goal, higher, why in TARGETS:
        v = t[table].get(method, {}).get(key)
        if v is None or v != v:
            out.append(f"| {label} | {goal} | — | no such parts |")
            continue
        met = v >= goal if higher else v <= goal
        status = "met" if met else f"missed by {abs(v - goal):.3g}: {why}"
        out.append(f"| {label} | {'≥' if higher else '≤'} {goal} | {v:.3g} | {status} |")
    return out


def ordering_line(t: dict) -> str:
    """The measured ranking of the articulation variants on the revolute axis error, beside the paper's."""
    rows = {k: t["table2"].get(k, {}) for k in (*ABLATION_ORDER_PAPER, "classical geometric fit")}
    ranked = sorted((r["revolute_axis_deg_mean"], k, r.get("revolute_axis_deg_median", float("nan")))
                    for k, r in rows.items() if r.get("revolute_axis_deg_mean") is not None)
    measured = " < ".join(f"{k} {m:.2f}° (median {med:.2f}°)" for m, k, med in ranked)
    return (f"Revolute axis error per exploration interaction, mean (median): {measured}. The paper ranks "
            "full < w/o heatmaps < ScrewNet-style, with errors of tens of degrees from the networks alone. "
            "Here every variant feeds the same geometric stage, whose fit of the observed motion decides the "
            "axis whenever it is good, so the networks differ only where they seed the fit or segment the "
            "part: a few interactions decide the means, and a network seed can lead the fit into a tilted "
            "local minimum the change-detection start of the classical fit avoids (and the reverse). The "
            "networks alone keep the paper's full-model lead on held-out val interactions "
            "(`results/articulation_eval.txt`); the refinement rounds of *ours* then settle the axis per part.")


def _f(v, fmt="{:.2f}") -> str:
    return fmt.format(v) if isinstance(v, int | float) and v == v else "—"


def benchmark_markdown(t: dict, meta: dict) -> str:
    lines = ["# houseditto benchmark: the paper's Tables I and II", "",
             f"Scenes: {meta['scenes']}, {t['discovery']['true_parts']} movable parts; {meta['minutes']:.1f} min "
             f"wall clock ({meta.get('workers', 1)} worker processes; {meta.get('scene_minutes', 0.0):.1f} "
             f"scene-minutes in all) on {meta['machine']}. Command: `{meta['command']}`.", "",
             "## Table I — interaction", "",
             "| method | precision | coverage prismatic | revolute > 15° | revolute > 30° |", "|---|---|---|---|---|"]
    for name, r in t["table1"].items():
        lines.append(f"| {name} | {_f(r['precision'])} | {_f(r['prismatic'])} | {_f(r['revolute_15'])} | "
                     f"{_f(r['revolute_30'])} |")
    for name, v in PAPER_TABLE_I.items():
        lines.append(f"| *{name}* | {v[0]:.2f} | {v[1]:.2f} | {v[2]:.2f} | {v[3]:.2f} |")
    lines += ["", "## Table II — articulation (mean errors; degrees, metres)", "",
              "| method | n | mobile IoU | prismatic axis° | revolute axis° | revolute pos @part (m) | "
              "revolute pos line (m) | type acc |", "|---|---|---|---|---|---|---|---|"]
    for name, r in t["table2"].items():
        lines.append(f"| {name} | {r.get('n', 0)} | {_f(r.get('iou'), '{:.3f}')} | "
                     f"{_f(r.get('prismatic_axis_deg_mean'))} | {_f(r.get('revolute_axis_deg_mean'))} | "
                     f"{_f(r.get('revolute_pos_part_m_mean'), '{:.3f}')} | "
                     f"{_f(r.get('revolute_pos_line_m_mean'), '{:.3f}')} | {_f(r.get('type_acc'), '{:.3f}')} |")
    for name, v in PAPER_TABLE_II.items():
        lines.append(f"| *{name}* | | {v[0]:.2f} | {v[1]:.2f} | {v[2]:.2f} | {v[3]:.2f} (normalised) | | |")
    d = t["discovery"]
    lines += ["", f"Part discovery: {d['found']} of {d['true_parts']} true parts found (recall {_f(d['recall'])}), "
              f"{d['predicted']} parts reported (precision {_f(d['precision'])}).", "",
              "## Per category (ours)", "", "| category | parts | prismatic cov | rev > 30° | rev axis° | "
              "rev pos @part (m) | pri axis° |", "|---|---|---|---|---|---|---|"]
    for c, r in t["per_category"].items():
        lines.append(f"| {c} | {r['parts']} | {_f(r['prismatic'])} | {_f(r['revolute_30'])} | "
                     f"{_f(r.get('revolute_axis_deg_mean'))} | {_f(r.get('revolute_pos_part_m_mean'), '{:.3f}')} | "
                     f"{_f(r.get('prismatic_axis_deg_mean'))} |")
    lines += ["", "## Targets (held-out test scenes, ours)", "", *target_lines(t), "", ordering_line(t)]
    lines += ["", "What differs from the paper: PyBullet box-built furniture in generated apartments instead of "
              "iGibson/CubiCasa5K scenes; a floating-ball gripper with a compliant pull; full-resolution "
              "1 cm observation clouds; a geometric stage after the network. Ours' IoU is over every "
              "interaction it made, exploration and refinement rounds (each round segmented on its own clouds); "
              "its axis errors are those of the consolidated part joints."]
    return "\n".join(lines) + "\n"
