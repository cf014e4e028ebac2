"""The aggregate of a benchmark folder, rebuilt from its per-scene files alone.

``OUT/benchmark_scenes/*.json`` (one per scene, each stamped with its config digest and provenance)
→ ``OUT/benchmark.json`` (the tables and ``meta``) and ``OUT/benchmark.md``. Files of more than one
digest are refused: an aggregate mixes no systems. ``houseditto eval --report-only OUT`` runs this.
"""

from __future__ import annotations

import json
from pathlib import Path

from houseditto.errors import HousedittoError
from houseditto.eval.provenance import RESULT_FORMAT

SCENES_DIR = "benchmark_scenes"


def load_scene_results(out_dir: str | Path) -> list[dict]:
    """The per-scene results of ``out_dir`` in file-name order; one config digest and format, or an error."""
    folder = Path(out_dir) / SCENES_DIR
    files = sorted(folder.glob("*.json"))
    if not files:
        raise HousedittoError(f"{folder}: no per-scene results (*.json) to report")
    results = []
    for f in files:
        try:
            results.append(json.loads(f.read_text()))
        except json.JSONDecodeError as exc:
            raise HousedittoError(f"{f}: not a per-scene result ({exc})") from None
    old = [f.name for f, r in zip(files, results) if r.get("format_version") != RESULT_FORMAT]
    if old:
        raise HousedittoError(f"{folder}: {len(old)} results of another format (e.g. {old[0]}; this version writes "
                              f"format {RESULT_FORMAT}); rerun `houseditto eval` into a new --out folder")
    digests = sorted({r.get("config_digest", "") for r in results})
    if len(digests) > 1:
        raise HousedittoError(f"{folder}: results of {len(digests)} configs mixed (digests "
                              f"{', '.join(d[:12] or '(none)' for d in digests)}); one aggregate is one system: "
                              "move the stale files away or rerun them")
    return results


def report_meta(results: list[dict]) -> dict:
    """Where the numbers came from, from the files' provenance: the digest, weights, commit(s), machine(s),
    command(s), executor(s), scene source, date range (UTC) and the scene-minutes spent."""
    prov = [r.get("provenance", {}) for r in results]

    def joined(key: str) -> str:
        return "; ".join(sorted({str(p.get(key, "")) for p in prov if p.get(key)}))

    dates = sorted(p["date"] for p in prov if p.get("date"))
    return {"scenes": len(results), "true_parts": sum(len(r["parts"]) for r in results),
            "config_digest": results[0].get("config_digest", "") if results else "",
            "weights": prov[0].get("weights", {}) if prov else {}, "commit": joined("commit"),
            "version": joined("version"), "machine": joined("machine"), "command": joined("command"),
            "executor": joined("executor"), "source": joined("source"),
            "precision_top_n": results[0]["precision_at_n"]["n"] if results else None,
            "date": f"{dates[0]} … {dates[-1]}" if len(dates) > 1 and dates[0] != dates[-1] else (dates or [""])[0],
            "scene_minutes": sum(r.get("seconds", 0.0) for r in results) / 60.0}


def write_report(out_dir: str | Path) -> dict:
    """Rebuild ``benchmark.json``, ``benchmark.md`` and ``benchmark.png`` (:mod:`houseditto.eval.plots`)
    in ``out_dir`` from its per-scene files; returns the tables."""
    from houseditto.eval.markdown import benchmark_markdown
    from houseditto.eval.plots import benchmark_figure
    from houseditto.eval.tables import tables
    from houseditto.io_utils import atomic_write_json, atomic_write_text

    out = Path(out_dir)
    results = load_scene_results(out)
    t = tables(results)
    meta = report_meta(results)
    atomic_write_json(out / "benchmark.json", {**t, "meta": meta})
    atomic_write_text(out / "benchmark.md", benchmark_markdown(t, meta))
    benchmark_figure(t, out / "benchmark.png", f"{meta['scenes']} scenes, {meta['true_parts']} movable parts")
    return t
