"""``benchmark.md``: Tables I and II (every headline ``value [lo, hi]``, its definition and its N), the
paper's numbers beside ours, the targets, and where the numbers came from (commit, weights, machine,
command, date) — all from :func:`houseditto.eval.tables.tables` and the per-scene provenance."""

from __future__ import annotations

PAPER_TABLE_I = {"3D AffordanceNet labels (paper)": (0.56, 0.23, 0.26, 0.03),
                 "ours w/o refinement (paper)": (0.66, 0.60, 0.72, 0.10),
                 "ours (paper)": (0.66, 0.60, 0.72, 0.55)}
PAPER_TABLE_II = {"ScrewNet-style (paper)": (0.34, 0.28, 46.19, 0.13),
                  "ours w/o refinement (paper)": (0.78, 0.04, 49.0, 0.06),
                  "ours w/o heatmaps (paper)": (0.78, 0.05, 31.0, 0.05),
                  "ours (paper)": (0.81, 0.04, 25.2, 0.04)}
"""The paper's numbers as printed (Table I: precision, prismatic coverage, revolute > 15°, > 30°; Table
II: mobile IoU, prismatic and revolute axis errors in degrees, revolute position error in units of the
object's size). ``ours (paper)`` precision and prismatic coverage are the w/o-refinement values, as
refinement adds no hotspot tries; the paper's precision is over the interactions its loop attempted."""

TARGETS = [  # (label, table, method, key, target, higher is better, why a miss happens)
    ("hotspot precision at N", "table1", "ours", "precision", 0.80, True,
     "look-alike static fronts and points near a hinge remain among the best-scored hotspots"),
    ("coverage prismatic", "table1", "ours", "prismatic", 0.90, True,
     "drawers whose hotspots lie on a neighbouring found part are skipped; sliding panels pulled "
     "backward do not move"),
    ("coverage revolute > 30°", "table1", "ours", "revolute_30", 0.80, True,
     "doors blocked by a neighbour or pulled close to the hinge open less than 30°"),
    ("mobile IoU, per exploration interaction", "table2", "ours", "iou_explore", 0.90, True,
     "one small opening: points of the part that only one cloud shows stay unexplained"),
    ("mobile IoU, every round", "table2", "ours", "iou_every_round", 0.90, True,
     "a door's far edge swinging out of view, its hinge-side strip that barely moves"),
    ("prismatic axis (°)", "table2", "ours", "prismatic_axis_deg_mean", 2.0, False,
     "a drawer pulled at a slant fits a slanted translation"),
    ("revolute axis (°)", "table2", "ours", "revolute_axis_deg_mean", 2.0, False,
     "a door seen from one side only can tilt its fitted hinge by a few degrees"),
    ("revolute pos @part (m)", "table2", "ours", "revolute_pos_part_m_mean", 0.03, False,
     "a tilted hinge fit moves the axis at the part"),
]
"""The project's targets for ours, each with the reason a miss happens; judged on the point value (the
interval is printed beside it)."""

ABLATION_ORDER_PAPER = ("ours w/o refinement", "ours w/o heatmaps", "ScrewNet-style")
"""The paper's ranking on the revolute axis error (Table II: 25.2° full with refinement, 49.0° w/o
refinement, 31.0° w/o heatmaps, 46.19° ScrewNet-style — w/o refinement is its network alone)."""


def _f(v, fmt="{:.2f}") -> str:
    return fmt.format(v) if isinstance(v, int | float) and v == v else "—"


def _ci(row: dict, key: str, fmt="{:.2f}") -> str:
    """``value [lo, hi]`` of ``row[key]`` and its interval; '—' when undefined."""
    v = row.get(key)
    lo, hi = row.get("ci", {}).get(key, [float("nan"), float("nan")])
    if not (isinstance(v, int | float) and v == v):
        return "—"
    return f"{fmt.format(v)} [{_f(lo, fmt)}, {_f(hi, fmt)}]"


def target_lines(t: dict) -> list[str]:
    """Markdown rows: each target, the value measured (with its interval), met or missed by how much (and why)."""
    out = ["| target | goal | measured [95% CI] | status |", "|---|---|---|---|"]
    for label, table, method, key, goal, higher, why in TARGETS:
        row = t[table].get(method, {})
        v, sign = row.get(key), "≥" if higher else "≤"
        if v is None or v != v:
            out.append(f"| {label} | {sign} {goal} | — | no such parts |")
            continue
        met = v >= goal if higher else v <= goal
        status = "met" if met else f"missed by {abs(v - goal):.3g}: {why}"
        out.append(f"| {label} | {sign} {goal} | {_ci(row, key, '{:.3g}')} | {status} |")
    return out


def ordering_line(t: dict) -> str:
    """The measured ranking of the articulation variants on the revolute axis error, beside the paper's."""
    rows = {k: t["table2"].get(k, {}) for k in (*ABLATION_ORDER_PAPER, "classical geometric fit")}
    ranked = sorted((r["revolute_axis_deg_mean"], k, r.get("revolute_axis_deg_median", float("nan")))
                    for k, r in rows.items() if r.get("revolute_axis_deg_mean") is not None)
    measured = " < ".join(f"{k} {m:.2f}° (median {med:.2f}°)" for m, k, med in ranked)
    return (f"Revolute axis error per exploration interaction, mean (median): {measured or '—'}. The paper "
            "ranks full < w/o heatmaps < ScrewNet-style, with errors of tens of degrees from the networks "
            "alone. Here every variant feeds the same geometric stage, whose fit of the observed motion decides "
            "the axis whenever it is good, so the networks differ only where they seed the fit or segment the "
            "part; the refinement rounds of *ours* then settle the axis per part.")


def _meta_lines(meta: dict) -> list[str]:
    w = meta.get("weights", {})
    weights = "; ".join(f"`{k}` = {v['name']} (sha256 {v['sha256'][:12]})" for k, v in sorted(w.items()))
    return [f"- Scenes: {meta['scenes']} ({meta.get('source', '')}), {meta.get('true_parts', 0)} movable parts; "
            f"{meta.get('scene_minutes', 0.0):.1f} scene-minutes in all.",
            f"- Command: `{meta.get('command', '')}`; executor: {meta.get('executor', '')}.",
            f"- Commit: `{meta.get('commit') or 'unknown'}`; houseditto {meta.get('version', '')}.",
            f"- Config digest: `{meta.get('config_digest', '')}` (settings + weight contents; "
            "`houseditto eval --report-only OUT` rebuilds this file from `OUT/benchmark_scenes/`).",
            f"- Weights: {weights or '—'}.",
            f"- Machine: {meta.get('machine', '')}; date (UTC): {meta.get('date', '')}."]


def benchmark_markdown(t: dict, meta: dict) -> str:
    """The report (module docstring); ``meta``: :func:`houseditto.eval.report.report_meta`."""
    b = t.get("bootstrap", {})
    n_top = meta.get("precision_top_n", "N")
    lines = ["# houseditto benchmark: the paper's Tables I and II", "", *_meta_lines(meta), "",
             f"Every headline number is `value [lo, hi]`: a bootstrap {int(100 * b.get('level', 0.95))}% interval "
             f"over scenes ({b.get('resamples', 0)} resamples of the {b.get('scenes', 0)} scenes, seed "
             f"{b.get('seed', 0)}).", "", "## Table I — interaction", "",
             f"*Precision at N*: of each method's hotspot list, the first N = {n_top} per scene (the same N for "
             "every method), each pulled from the scanned state in three directions; a hit opens a part "
             "> 5 cm / > 15°. *Loop hit rate*: tried hotspots that opened a part / hotspots its loop tried (the "
             "loop skips hotspots on found parts). *Coverage*: parts opened by the loop (prismatic > 5 cm, "
             "revolute > 15° / > 30°) — every method through the same loop (spread order, skipping, "
             "refinement); *w/o refinement* counts exploration pulls only.", "",
             "| method | precision at N (pulled) | loop hit rate (tried) | coverage prismatic | revolute > 15° | "
             "revolute > 30° |", "|---|---|---|---|---|---|"]
    for name, r in t["table1"].items():
        lines.append(f"| {name} | {_ci(r, 'precision')} ({r['precision_tried']}) | "
                     f"{_ci(r, 'loop_hit_rate')} ({r['loop_tried']}) | {_ci(r, 'prismatic')} | "
                     f"{_ci(r, 'revolute_15')} | {_ci(r, 'revolute_30')} |")
    r = next(iter(t["table1"].values()), {})
    lines.append(f"| parts | | | {r.get('n_prismatic', 0)} | {r.get('n_revolute', 0)} | {r.get('n_revolute', 0)} |")
    for name, v in PAPER_TABLE_I.items():
        lines.append(f"| *{name}* | {v[0]:.2f} (over its loop's tries) | | {v[1]:.2f} | {v[2]:.2f} | {v[3]:.2f} |")
    lines += ["", "## Table II — articulation (mean errors; degrees, metres)", "",
              "Baselines: every exploration interaction of ours (the same clouds for each; n interactions). "
              "*ours*: mobile IoU both per exploration interaction (its first estimate per tried hotspot) and "
              "over every round (exploration and refinement interactions, each on its own clouds); its errors "
              "are those of its final part joints matched to the true parts (n parts).", "",
              "| method | n | mobile IoU, per exploration interaction | mobile IoU, every round (n) | "
              "prismatic axis° | revolute axis° | revolute pos @part (m) | revolute pos line (m) | type acc |",
              "|---|---|---|---|---|---|---|---|---|"]
    for name, r in t["table2"].items():
        every = f"{_ci(r, 'iou_every_round', '{:.3f}')} ({r['n_every_round']})" if "n_every_round" in r else "—"
        n = f"{r.get('n', 0)} parts" if name == "ours" else f"{r.get('n', 0)} interactions"
        lines.append(f"| {name} | {n} | {_ci(r, 'iou_explore', '{:.3f}')} | {every} | "
                     f"{_ci(r, 'prismatic_axis_deg_mean')} | {_ci(r, 'revolute_axis_deg_mean')} | "
                     f"{_ci(r, 'revolute_pos_part_m_mean', '{:.3f}')} | {_ci(r, 'revolute_pos_line_m_mean', '{:.3f}')} "
                     f"| {_f(r.get('type_acc'), '{:.3f}')} |")
    for name, v in PAPER_TABLE_II.items():
        lines.append(f"| *{name}* | | {v[0]:.2f} (definition unstated) | | {v[1]:.2f} | {v[2]:.2f} | "
                     f"{v[3]:.2f} (normalised) | | |")
    lines += ["", "## Part discovery (each loop)", "", "| loop | true parts | found | reported | recall | precision |",
              "|---|---|---|---|---|---|"]
    for loop, d in t["discovery"].items():
        lines.append(f"| {loop} | {d['true_parts']} | {d['found']} | {d['predicted']} | {_ci(d, 'recall')} | "
                     f"{_ci(d, 'precision')} |")
    lines += ["", "## Per category (ours)", "", "| category | parts | prismatic cov | rev > 30° | rev axis° | "
              "rev pos @part (m) | pri axis° |", "|---|---|---|---|---|---|---|"]
    for c, r in t["per_category"].items():
        lines.append(f"| {c} | {r['parts']} | {_f(r['prismatic'])} | {_f(r['revolute_30'])} | "
                     f"{_f(r.get('revolute_axis_deg_mean'))} | {_f(r.get('revolute_pos_part_m_mean'), '{:.3f}')} | "
                     f"{_f(r.get('prismatic_axis_deg_mean'))} |")
    lines += ["", f"## Targets (ours, on these scenes: {meta.get('source', '')})", "", *target_lines(t), "",
              ordering_line(t)]
    lines += ["", "What differs from the paper: PyBullet box-built furniture in generated apartments instead of "
              "iGibson/CubiCasa5K scenes; a floating-ball gripper with a compliant pull; full-resolution "
              "1 cm observation clouds; a geometric stage after the network; a hotspot verifier (a second look) "
              "before the loop."]
    return "\n".join(lines) + "\n"
