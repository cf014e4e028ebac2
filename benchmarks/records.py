"""Per-scene result records and the code that made them: a table is built only from records whose
config digest (settings, weights by content, the package's source; :func:`houseditto.eval.provenance.config_digest`)
is the current one, so that one table never mixes systems."""

from __future__ import annotations

import json
from pathlib import Path


def current_records(folder: Path, digest: str) -> tuple[dict[str, dict], list[str]]:
    """The records ``folder/*.json`` made with ``digest`` (file stem → record), and the stems of the
    others (stale: made by other code, settings or weights; a rerun recomputes them), sorted."""
    current, stale = {}, []
    for path in sorted(Path(folder).glob("*.json")):
        record = json.loads(path.read_text())
        if record.get("digest") == digest:
            current[path.stem] = record
        else:
            stale.append(path.stem)
    return current, stale


def stale_note(stale: dict[str, list[str]]) -> str:
    """One markdown line naming the stale records of each group (``""`` when there are none)."""
    parts = [f"{group}: {', '.join(names)}" for group, names in stale.items() if names]
    return f"\nLeft out, made by other code or settings (rerun to include them): {'; '.join(parts)}." if parts else ""


def run_record(summary: dict) -> dict:
    """The scored fields of one ``houseditto run`` (:func:`houseditto.app.run_scene`'s summary): parts
    true, found and predicted by joint type, axis errors (deg) of the found parts, and the loop's own
    account (tries, when each new part came, the coverage phase, why it stopped, seconds)."""
    ev, st = summary["evaluation"], summary["stats"]
    types = [t["joint_type"] for t in ev["truth_parts"]]
    found_types = [types[i] for i in ev["found"]]
    loop = ("new_part_at_try", "deferred_tried_at_try", "skipped_static_region", "static_regions",
            "coverage_tried", "coverage_new_parts", "hotspots", "hotspots_end", "coverage_new_part_at_try",
            "coverage_scores", "stop_reason")
    return {"true_parts": ev["true_parts"], "found": len(ev["found"]), "predicted": ev["predicted_parts"],
            "true_prismatic": types.count("prismatic"), "found_prismatic": found_types.count("prismatic"),
            "true_revolute": types.count("revolute"), "found_revolute": found_types.count("revolute"),
            "axis_deg": {jt: [r["axis_deg"] for r in ev["rows"] if r["joint_type"] == jt]
                         for jt in ("prismatic", "revolute")},
            "tried": st["hotspots_tried"], **{k: st[k] for k in loop}, "seconds": st["timings_s"]["total_s"]}
