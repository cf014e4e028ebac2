"""``houseditto data stats DIR``: class balance, per-category counts and motion histograms."""

from __future__ import annotations

from collections import Counter
from pathlib import Path

import numpy as np

from houseditto.data.storage import load_summary, read_manifest


def dataset_stats(root: str | Path) -> dict:
    """Numbers behind the printed report (read from the manifest and the shard summaries)."""
    root = Path(root)
    manifest = read_manifest(root)
    seeds = [int(s.split("_")[1]) for s in manifest["shards"]]
    parts, moved, samples = Counter(), Counter(), []
    for seed in seeds:
        s = load_summary(root, seed)
        parts.update(p["category"] for p in s["parts"])
        moved.update(s["parts"][k]["category"] for k in s["moved_parts"])
        samples += s["samples_meta"]
    c = manifest["counts"]
    rev = np.array([abs(m["state"]) for m in samples if m["joint_type"] == "revolute"])
    pri = np.array([abs(m["state"]) for m in samples if m["joint_type"] == "prismatic"])
    return {
        "scenes": c["scenes"], "failed": manifest["scene_seeds"]["failed"], "tries": c["tries"],
        "positive_tries": c["positive_tries"],
        "positive_fraction": c["positive_tries"] / max(c["tries"], 1),
        "parts": dict(parts), "parts_moved": dict(moved),
        "samples": dict(Counter(m["category"] for m in samples)),
        "sample_kinds": dict(Counter(m["kind"] for m in samples)),
        "revolute_deg": np.rad2deg(rev).tolist(), "prismatic_m": pri.tolist(),
    }


def _histogram(values, edges, unit: str) -> list[str]:
    counts, _ = np.histogram(values, bins=edges)
    top = max(int(counts.max()) if len(counts) else 0, 1)
    return [f"  {a:6.1f}–{b:<6.1f}{unit} {'#' * round(40 * n / top):40s} {n}"
            for a, b, n in zip(edges[:-1], edges[1:], counts)]


def format_stats(st: dict) -> str:
    lines = [f"scenes: {st['scenes']}  (failed: {len(st['failed'])})",
             f"affordance tries: {st['tries']}, positive {st['positive_tries']} "
             f"({100 * st['positive_fraction']:.1f}%), negative {st['tries'] - st['positive_tries']}",
             "", f"{'category':18s} {'parts':>6s} {'moved':>6s} {'samples':>8s}"]
    for cat in sorted(st["parts"]):
        lines.append(f"{cat:18s} {st['parts'][cat]:6d} {st['parts_moved'].get(cat, 0):6d} "
                     f"{st['samples'].get(cat, 0):8d}")
    lines.append(f"sample kinds: {st['sample_kinds']}")
    lines += ["", "revolute |state change| (deg):"]
    lines += _histogram(st["revolute_deg"], np.arange(0, 121, 15), "°")
    lines += ["prismatic |state change| (cm):"]
    lines += _histogram(np.asarray(st["prismatic_m"]) * 100, np.arange(0, 51, 5), "cm")
    return "\n".join(lines)
