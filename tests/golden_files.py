"""Golden outputs: a run's ``articulation.json`` and ``scene.urdf``, rounded, compared with a tolerance.

The files under ``tests/golden/`` are the outputs of one fixed run (:data:`GOLDEN_RUN`), rounded to
:data:`DECIMALS` and without timings. A fresh run matches when its text has the same skeleton (every
character that is not part of a number) and every number lies within :data:`TOLERANCE` of the
golden one: a changed structure (a part more or less, another joint type, a renamed link) fails, and
so does any number that moved by more than float noise across machines.

Regenerate after an intended change (and say why in the commit)::

    python tests/golden_files.py
"""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path

GOLDEN = Path(__file__).resolve().parent / "golden"
DECIMALS = 4
TOLERANCE = 2e-3
"""Absolute tolerance on every number (m, rad, counts): float noise across CPUs, not behaviour."""
NUMBER = re.compile(r"-?\d+\.?\d*(?:[eE][-+]?\d+)?")
GOLDEN_RUN = {"category": "base_cabinet", "seed": 0, "max_hotspots_tried": 40, "patience": 15}
"""The run behind the golden files: one base cabinet (a drawer, two doors) against a wall."""


def run_config():
    """The :class:`~houseditto.pipeline.system.SystemConfig` of the golden run."""
    from dataclasses import replace

    from houseditto.pipeline.system import SystemConfig

    base = SystemConfig()
    return replace(base, explore=replace(base.explore, max_hotspots_tried=GOLDEN_RUN["max_hotspots_tried"],
                                         patience=GOLDEN_RUN["patience"]))


def rounded_outputs(out: Path) -> dict[str, str]:
    """``articulation.json`` (no timings) and ``scene.urdf`` of a run folder, numbers rounded."""
    doc = json.loads((out / "articulation.json").read_text())
    doc["stats"].pop("timings_s", None)
    doc.pop("source", None)  # the scene's path: where the run happened to write it
    texts = {"articulation.json": json.dumps(doc, indent=1, sort_keys=True) + "\n",
             "scene.urdf": (out / "scene.urdf").read_text()}
    return {name: NUMBER.sub(lambda m: _round(m.group(0)), text) for name, text in texts.items()}


def _round(token: str) -> str:
    if token.lstrip("-").isdigit():  # integers (counts, ids, versions) as they are
        return token
    value = round(float(token), DECIMALS)
    return "0" if value == 0 else repr(value)


def differences(fresh: str, golden: str) -> list[str]:
    """Where ``fresh`` differs from ``golden`` beyond :data:`TOLERANCE` (empty when it matches)."""
    skeleton_fresh, skeleton_golden = NUMBER.sub("#", fresh), NUMBER.sub("#", golden)
    if skeleton_fresh != skeleton_golden:
        a, b = skeleton_fresh.splitlines(), skeleton_golden.splitlines()
        first = next((i for i, (x, y) in enumerate(zip(a, b)) if x != y), min(len(a), len(b)))
        return [f"structure differs at line {first + 1}: {a[first:first + 1]} vs golden {b[first:first + 1]}"]
    out = []
    for x, y in zip(NUMBER.finditer(fresh), NUMBER.finditer(golden)):
        if abs(float(x.group(0)) - float(y.group(0))) > TOLERANCE:
            line = fresh.count("\n", 0, x.start()) + 1
            out.append(f"line {line}: {x.group(0)} vs golden {y.group(0)}")
    return out


def regenerate() -> None:
    import tempfile

    from houseditto.app import run_scene
    from houseditto.assets.apartment import write_object_scene

    with tempfile.TemporaryDirectory() as tmp:
        scene = write_object_scene(GOLDEN_RUN["category"], GOLDEN_RUN["seed"], Path(tmp) / "scene")
        run_scene(scene, Path(tmp) / "out", run_config(), progress=False)
        GOLDEN.mkdir(exist_ok=True)
        for name, text in rounded_outputs(Path(tmp) / "out").items():
            (GOLDEN / name).write_text(text)
            print(f"wrote {GOLDEN / name}")


if __name__ == "__main__":
    sys.exit(regenerate())
