"""``python -m houseditto.validation_source --out DIR [--scenes 10] [--seed 0]``: write the set and
print a table of scenes and joint counts."""

from __future__ import annotations

import argparse
import sys

from houseditto.validation_source.scenes import DEFAULT_SCENES, build_validation_set


def format_table(manifest: dict) -> str:
    """A plain-text table: one row per scene (objects, revolute, prismatic, joints), then the total."""
    rows = [f"{'scene':<10} {'objects':>7} {'revolute':>8} {'prismatic':>9} {'joints':>6}  largest"]
    for s in manifest["scenes"]:
        rev = sum(o["revolute"] for o in s["objects"])
        pri = sum(o["prismatic"] for o in s["objects"])
        big = max(s["objects"], key=lambda o: o["joints"])
        rows.append(f"{s['path'].split('/')[0]:<10} {len(s['objects']):>7} {rev:>8} {pri:>9} {s['joints']:>6}  "
                    f"{big['name']} ({big['joints']})")
    rows.append(f"{'total':<10} {sum(len(s['objects']) for s in manifest['scenes']):>7} {'':>8} {'':>9} "
                f"{manifest['total_joints']:>6}")
    return "\n".join(rows)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m houseditto.validation_source", description=__doc__)
    ap.add_argument("--out", required=True, help="folder to write scene_NN/ and manifest.json into")
    ap.add_argument("--scenes", type=int, default=DEFAULT_SCENES, help="number of scenes (default 10)")
    ap.add_argument("--seed", type=int, default=0, help="seed of the whole set (default 0)")
    args = ap.parse_args(argv)
    if args.scenes < 1:
        ap.error("--scenes must be at least 1")
    print(format_table(build_validation_set(args.out, args.scenes, args.seed)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
