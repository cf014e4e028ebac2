"""The Python API on the recorded cabinet: hotspots on a person's y-up scan, then the joint of each
recorded pull, compared with the simulator's truth.

    python examples/python_api.py
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from houseditto.api import estimate_joint, scan_hotspots
from houseditto.conventions import axis_angle_error
from houseditto.pipeline.system import SystemConfig, load_estimator
from houseditto.scan_io import read_cloud_file, to_z_up

HERE = Path(__file__).resolve().parent / "recorded_cabinet"


def main() -> int:
    found = scan_hotspots(HERE / "scan.ply", up="y")
    print(f"{len(found.scan):,} scan points, {len(found.hotspots)} hotspots; best three (z-up, m):")
    for h in found.hotspots[:3]:
        print(f"  {np.round(h.point, 3)} score {h.score:.2f}")
    doc = json.loads((HERE / "interactions" / "interactions.json").read_text())
    truth = json.loads((HERE / "truth.json").read_text())["joints"]
    estimator = load_estimator(SystemConfig())  # loaded once, used for every pull
    for rec, true in zip(doc["interactions"], truth):
        before, after = (read_cloud_file(HERE / "interactions" / rec[k], doc["up"]) for k in ("before", "after"))
        c0, c1 = (to_z_up(np.asarray(rec[k], np.float64)[None], doc["up"])[0] for k in ("contact_before",
                                                                                        "contact_after"))
        joint = estimate_joint(before.xyz, after.xyz, c0, c1, before.rgb, after.rgb, estimator=estimator)
        true_axis = to_z_up(np.asarray(true["axis"], np.float64)[None], doc["up"])[0]
        unit = "m" if joint.joint_type == "prismatic" else "deg"
        state = joint.state if unit == "m" else np.degrees(joint.state)
        print(f"{rec['before']}: {joint.joint_type} (truth {true['joint_type']}), axis error "
              f"{np.degrees(axis_angle_error(joint.axis, true_axis)):.2f} deg, opened {state:.2f} {unit}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
