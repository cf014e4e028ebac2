"""When should the coverage phase stop? Its stop rules replayed on recorded runs, per source.

    python benchmarks/stop_rules.py --runs results/generalisation/validation_source/scenes/default \
        --runs results/generalisation/val_apartments/scenes/default --out results/stop_rules

Each ``--runs`` folder holds the per-scene records of :mod:`benchmarks.generalisation` (one variant, its
coverage phase run with no stop rule but ``coverage.max_tries``). A stop rule only cuts the sequence of
coverage tries short, and the sequence up to the cut does not depend on the rule, so each rule is
replayed exactly on the records: the phase stops before try *c* when ``patience`` tries in a row found
no new part, or when try *c*'s grasp scored (adapted) below ``min_score`` (while the loop has found
no part, below the lower of ``min_score`` and the shipped ``CoverageConfig.min_score_no_part``).

Numbers per source (pooled over its scenes): *parts kept* = new parts the loop filed before the cut
/ all it filed; *recall* = true movable parts matched / true movable parts, estimated as each scene's
matched parts × its parts kept (parts filed are 96–100% true ones, so this is close; the chosen rule
is then confirmed by a real run); *tries per part* = hotspot tries + coverage tries before the cut,
over true movable parts. The hotspot phase is left as recorded.
"""

from __future__ import annotations

import argparse
import json
from dataclasses import replace
from pathlib import Path

from houseditto.io_utils import atomic_write_json, atomic_write_text
from houseditto.pipeline.loop.coverage import CoverageConfig

PATIENCES = (0, 5, 10, 15, 20, 30, 40, 60, 80, 100)
"""Coverage patience values replayed (0: never)."""
MIN_SCORES = (0.0, 0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.4, 0.5)
"""Coverage score thresholds replayed (0: never)."""


def coverage_cut(record: dict, patience: int, min_score: float) -> int:
    """Coverage tries made before the rule (``patience``, ``min_score``; 0: off) stops the phase; the
    score bar is :meth:`CoverageConfig.stop_score <houseditto.pipeline.loop.coverage.CoverageConfig.stop_score>`
    with that ``min_score`` (lower while the loop has found no part)."""
    rule = replace(CoverageConfig(), min_score=min_score)
    found_at, scores = record["coverage_new_part_at_try"], record["coverage_scores"]
    found_before = len(record["new_part_at_try"]) - len(found_at)  # parts of the hotspot phase
    last = 0
    for c in range(1, record["coverage_tried"] + 1):
        if patience and (c - 1) - last >= patience:
            return c - 1
        if scores[c - 1] < rule.stop_score(bool(found_before or last)):
            return c - 1
        if c in found_at:
            last = c
    return record["coverage_tried"]


def replay(records: list[dict], patience: int, min_score: float) -> dict:
    """Pooled numbers of one rule over ``records`` (module docstring)."""
    true = sum(r["true_parts"] for r in records)
    kept = filed = tries = 0
    recall = 0.0
    for r in records:
        cut = coverage_cut(r, patience, min_score)
        hot_tries = r["tried"] - r["coverage_tried"]
        n_filed = len(r["new_part_at_try"])
        n_kept = n_filed - sum(1 for c in r["coverage_new_part_at_try"] if c > cut)
        kept, filed, tries = kept + n_kept, filed + n_filed, tries + hot_tries + cut
        recall += r["found"] * (n_kept / n_filed if n_filed else 1.0)
    return {"patience": patience, "min_score": min_score, "parts_kept": kept, "parts_filed": filed,
            "recall": recall / max(true, 1), "tries_per_part": tries / max(true, 1), "true_parts": true,
            "scenes": len(records)}


def load(folder: Path) -> list[dict]:
    records = [json.loads(p.read_text()) for p in sorted(folder.glob("*.json"))]
    missing = [r["scene"] for r in records if "coverage_scores" not in r]
    if missing:
        raise SystemExit(f"{folder}: records without coverage_scores ({', '.join(missing)}): rerun them")
    return records


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", action="append", required=True, help="a folder of per-scene records (repeatable)")
    ap.add_argument("--out", required=True)
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    table, lines = {}, []
    for folder in map(Path, args.runs):
        records = load(folder)
        name = f"{folder.parent.parent.name} / {folder.name}" if folder.parent.name == "scenes" else folder.name
        rows = [replay(records, p, s) for p in PATIENCES for s in MIN_SCORES]
        table[name] = {"runs": str(folder), "rows": rows}
        cell = {(r["patience"], r["min_score"]): r for r in rows}
        lines += [f"### {name} ({len(records)} scenes, {rows[0]['true_parts']} true parts): recall (est.) / "
                  "tries per part", "",
                  "| patience \\ min score | " + " | ".join(f"{s:g}" if s else "–" for s in MIN_SCORES) + " |",
                  "|---|" + "---|" * len(MIN_SCORES)]
        lines += [f"| {p or '–'} | " + " | ".join(f"{cell[p, s]['recall']:.3f} / {cell[p, s]['tries_per_part']:.2f}"
                                               for s in MIN_SCORES) + " |" for p in PATIENCES]
        lines.append("")
    text = "\n".join(lines)
    atomic_write_text(out / "stop_rules.md", text)
    atomic_write_json(out / "stop_rules.json", table)
    _plot(table, out / "stop_rules.png")
    print(text)
    return 0


def _plot(table: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    for name, t in table.items():
        by_tries = sorted(t["rows"], key=lambda r: r["tries_per_part"])
        pat = [r for r in by_tries if r["min_score"] == 0.0]
        thr = [r for r in by_tries if r["patience"] == 0]  # the two rules alone (the table has every pair)
        line, = ax.plot([r["tries_per_part"] for r in pat], [r["recall"] for r in pat], "o-", label=f"{name}: patience")
        ax.plot([r["tries_per_part"] for r in thr], [r["recall"] for r in thr], "s--", color=line.get_color(),
                label=f"{name}: min score")
    ax.set_xlabel("tries per true movable part")
    ax.set_ylabel("discovery recall (estimated)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


if __name__ == "__main__":
    raise SystemExit(main())
