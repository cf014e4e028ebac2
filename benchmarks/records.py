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
