"""The paper's Tables I and II from per-scene benchmark results (:mod:`houseditto.eval.benchmark`):
pure functions of the per-scene files, every headline number with a bootstrap 95% interval over
scenes (:mod:`houseditto.eval.bootstrap`), stored beside it as ``ci[key] = [lo, hi]``.

Table I (interaction), one row per method (:data:`TABLE_I_METHODS`), each through the same loop:

* ``precision``: precision at N — of the method's hotspot list (best score first), the first N per
  scene (N = ``BenchmarkConfig.precision_top_n``, the same for every method; fewer when the list is
  shorter) pulled from the scanned state in the three directions; hits / hotspots pulled, pooled over
  scenes (``precision_tried`` = the pooled denominator).
* ``loop_hit_rate``: the loop's own hit rate — tried hotspots whose exploration pulls opened a part /
  hotspots the loop tried (``loop_tried``); the loop skips hotspots on parts it has found, so this is
  lower than precision at N by design.
* coverage: fraction of the scenes' movable parts opened by the loop — prismatic > 5 cm, revolute
  > 15° and > 30° (``n_prismatic``, ``n_revolute`` parts) — by exploration pulls alone (*w/o
  refinement*) or by every pull (refinement included).

Table II (articulation): baselines on every exploration interaction of ours (the same clouds for every
method; ``n`` interactions): ``iou_explore`` (mobile IoU per exploration interaction), mean axis and
position errors. *ours*: ``iou_explore`` (its first estimate per tried hotspot, = ours w/o refinement),
``iou_every_round`` (every interaction it made, exploration and refinement rounds, each segmented on
its own clouds; ``n_every_round``), and the errors of its final part joints matched to the true parts
(``n`` matched parts).
"""

from __future__ import annotations

import numpy as np

from houseditto.conventions import MOVED_PRISMATIC_M
from houseditto.eval.bootstrap import BootstrapConfig, SceneBootstrap
from houseditto.eval.metrics import summarise

TABLE_I_METHODS = {  # row → (loop and hotspot list it uses, openings: exploration pulls or every pull)
    "annotation-style map, same loop": ("annotation-style", "open_all"),
    "annotation-style map + verifier, same loop": ("annotation-style + verifier", "open_all"),
    "ours w/o refinement": ("ours", "open_explore"),
    "ours": ("ours", "open_all"),
}
"""Table I's rows: the annotation-trained affordance map through ours' loop (spread order, skipping,
refinement; verifier off and on), and ours (self-supervised map + verifier) without and with refinement."""

TABLE_II_BASELINES = ("ScrewNet-style", "ours w/o refinement", "ours w/o heatmaps", "classical geometric fit")
ERROR_KEYS = (("prismatic", "axis_deg"), ("revolute", "axis_deg"), ("revolute", "pos_part_m"),
              ("revolute", "pos_line_m"))
"""Table II's mean errors (joint type, metric): axis angle (degrees), axis position at the part and
line to line (m)."""


def coverage(openings: np.ndarray, kinds: list[str]) -> dict:
    """Fractions of parts opened: prismatic > 5 cm, revolute > 15° and > 30° (``openings`` rad or m)."""
    o, k = np.asarray(openings), np.asarray(kinds)
    pri, rev = o[k == "prismatic"], o[k == "revolute"]

    def frac(x) -> float:
        return float(np.mean(x)) if len(x) else float("nan")

    return {"prismatic": frac(pri > MOVED_PRISMATIC_M), "revolute_15": frac(rev > np.deg2rad(15)),
            "revolute_30": frac(rev > np.deg2rad(30)), "n_prismatic": len(pri), "n_revolute": len(rev)}


def _coverage_counts(opening, kinds) -> dict[str, tuple[int, int]]:
    """Per coverage key, (parts opened, parts of that kind) in one scene."""
    o, k = np.asarray(opening, np.float64), np.asarray(kinds)
    pri, rev = o[k == "prismatic"], o[k == "revolute"]
    return {"prismatic": (int((pri > MOVED_PRISMATIC_M).sum()), len(pri)),
            "revolute_15": (int((rev > np.deg2rad(15)).sum()), len(rev)),
            "revolute_30": (int((rev > np.deg2rad(30)).sum()), len(rev))}


def _put(out: dict, key: str, stat: tuple[float, float, float]) -> None:
    out[key] = stat[0]
    out.setdefault("ci", {})[key] = [stat[1], stat[2]]


def _mean_sums(rows: list[dict], key: str, joint_type: str | None = None) -> tuple[float, int]:
    vals = [r[key] for r in rows if key in r and (joint_type is None or r["joint_type"] == joint_type)]
    return float(np.sum(vals)) if vals else 0.0, len(vals)


def _add_means(out: dict, boot: SceneBootstrap, per_scene_rows: list[list[dict]], iou_key: str | None) -> None:
    """Mean IoU (as ``iou_key``) and the mean errors of :data:`ERROR_KEYS`, each with its interval."""
    def stat(key, jt=None):
        sums = [_mean_sums(rows, key, jt) for rows in per_scene_rows]
        return boot.ratio([s for s, _ in sums], [n for _, n in sums])

    if iou_key:
        out.pop("iou", None)
        _put(out, iou_key, stat("iou"))
    for jt, key in ERROR_KEYS:
        if out.get(f"{jt}_{key}_mean") is not None:
            _put(out, f"{jt}_{key}_mean", stat(key, jt))


def _table1(results: list[dict], boot: SceneBootstrap) -> dict:
    t1 = {}
    for name, (loop, opened) in TABLE_I_METHODS.items():
        if any(loop not in r["loops"] for r in results):  # a run without the baselines
            continue
        row: dict = {}
        lists = [r["precision_at_n"]["lists"][loop] for r in results]
        loops = [r["loops"][loop] for r in results]
        _put(row, "precision", boot.ratio([x["hits"] for x in lists], [x["tried"] for x in lists]))
        row["precision_tried"] = int(sum(x["tried"] for x in lists))
        _put(row, "loop_hit_rate", boot.ratio([x["hits"] for x in loops], [x["tried"] for x in loops]))
        row["loop_tried"] = int(sum(x["tried"] for x in loops))
        counts = [_coverage_counts(x[opened], [p["joint_type"] for p in r["parts"]]) for x, r in zip(loops, results)]
        for key in ("prismatic", "revolute_15", "revolute_30"):
            _put(row, key, boot.ratio([c[key][0] for c in counts], [c[key][1] for c in counts]))
        row["n_prismatic"] = int(sum(c["prismatic"][1] for c in counts))
        row["n_revolute"] = int(sum(c["revolute_15"][1] for c in counts))
        t1[name] = row
    return t1


def _discovery(results: list[dict], boot: SceneBootstrap, loop: str) -> dict:
    found = [len(r["loops"][loop]["match"]["found"]) for r in results]
    true = [len(r["parts"]) for r in results]
    predicted = [r["loops"][loop]["match"]["predicted_parts"] for r in results]
    d = {"true_parts": int(sum(true)), "found": int(sum(found)), "predicted": int(sum(predicted))}
    _put(d, "recall", boot.ratio(found, true))
    _put(d, "precision", boot.ratio(found, predicted))
    return d


def tables(results: list[dict], bootstrap: BootstrapConfig | None = None) -> dict:
    """Table I, Table II, part discovery per loop and ours' per-category breakdown from per-scene results."""
    bootstrap = bootstrap or BootstrapConfig()
    boot = SceneBootstrap(len(results), bootstrap)
    t2 = {}
    for name in TABLE_II_BASELINES:
        per_scene = [r["table2"][name] for r in results]
        t2[name] = summarise([row for rows in per_scene for row in rows])
        _add_means(t2[name], boot, per_scene, "iou_explore")
    final = [r["loops"]["ours"]["match"]["rows"] for r in results]
    ours = summarise([row for rows in final for row in rows])
    _add_means(ours, boot, final, None)
    every = [r["table2"]["ours, every round"] for r in results]
    explore = [r["table2"]["ours w/o refinement"] for r in results]
    for key, per_scene in (("iou_explore", explore), ("iou_every_round", every)):
        sums = [_mean_sums(rows, "iou") for rows in per_scene]
        _put(ours, key, boot.ratio([s for s, _ in sums], [n for _, n in sums]))
    ours["n_explore"] = sum(len(x) for x in explore)
    ours["n_every_round"] = sum(len(x) for x in every)
    t2["ours"] = ours
    loops = sorted({k for r in results for k in r["loops"]}, key=lambda k: (k != "ours", k))
    discovery = {loop: _discovery(results, boot, loop) for loop in loops}
    kinds = [p["joint_type"] for r in results for p in r["parts"]]
    cats = [p["category"] for r in results for p in r["parts"]]
    opened = np.concatenate([r["loops"]["ours"]["open_all"] for r in results]) if results else np.zeros(0)
    rows_all = [row for rows in final for row in rows]
    per_cat = {}
    for c in sorted(set(cats)):
        idx = [i for i, x in enumerate(cats) if x == c]
        sub = summarise([row for row in rows_all if row["category"] == c])
        per_cat[c] = {"parts": len(idx), **coverage(opened[idx], [kinds[i] for i in idx]),
                      **{k: v for k, v in sub.items() if k.endswith("axis_deg_mean")
                         or k.endswith("pos_part_m_mean") or k == "n"}}
    return {"table1": _table1(results, boot), "table2": t2, "discovery": discovery, "per_category": per_cat,
            "bootstrap": {"resamples": bootstrap.resamples, "seed": bootstrap.seed, "level": bootstrap.level,
                          "unit": "scene", "scenes": len(results)}}
