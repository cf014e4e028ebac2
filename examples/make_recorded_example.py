"""Make ``examples/recorded_cabinet/``: a "real-world style" input for ``houseditto run --scan``.

    python examples/make_recorded_example.py            # rewrites examples/recorded_cabinet/

What a person would record with a depth camera and their hand, made in simulation with the sensor
noise model (depth noise, missing pixels, camera pose error): the scan of a kitchen base cabinet
standing against a wall (``scan.ply``, binary PLY, metres, **y up** as many phone/SLAM tools write),
and for each of its parts one interaction — partial clouds before and after a hand pulled it open
(``interactions/NNN_before.ply`` / ``NNN_after.ply``) and where the hand touched the part and where
that point ended up (``interactions/interactions.json``). ``truth.json`` holds the simulator's joints
in the same (y-up) frame so a reader can check the result; houseditto never reads it.
"""

from __future__ import annotations

import json
import tempfile
from pathlib import Path

import numpy as np

from houseditto.assets.apartment import write_object_scene
from houseditto.assets.scene_spec import load_scene
from houseditto.scan_io import write_ply
from houseditto.sim.camera import SensorNoise
from houseditto.sim.oracle import opening_grasps
from houseditto.sim.robot import SimRobot
from houseditto.sim.sensing import TRAINING_SCAN, ObserveConfig, observe_object
from houseditto.types import ObjectObservation

OUT = Path(__file__).resolve().parent / "recorded_cabinet"
CROP_M = 0.5
"""Half-size of the cube kept around the contact in the interaction clouds (metres)."""


def to_y_up(xyz: np.ndarray) -> np.ndarray:
    """World z-up (x, y, z) → the y-up file frame (x, z, −y); ``--up y`` undoes it."""
    xyz = np.asarray(xyz, dtype=np.float64).reshape(-1, 3)
    return np.stack([xyz[:, 0], xyz[:, 2], -xyz[:, 1]], 1)


def _crop(cloud, centre):
    keep = np.all(np.abs(cloud.xyz - np.asarray(centre, np.float32)) <= CROP_M, axis=1)
    return cloud.xyz[keep], cloud.rgb[keep]


def main() -> None:
    noise = SensorNoise()
    observe = ObserveConfig()
    (OUT / "interactions").mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        scene = load_scene(write_object_scene("base_cabinet", 1, tmp))
        with SimRobot(scene, TRAINING_SCAN, observe, noise=noise, seed=7) as robot:
            scan = robot.scan()
            write_ply(OUT / "scan.ply", to_y_up(scan.xyz), scan.rgb)
            world, records, truth = robot.world, [], []
            for k, joint in enumerate(world.joints):
                robot.reset()
                centre = joint.part_centre + 0.05 * np.array([1.0, 0.0, 0.0])
                look = observe_object(world, centre, [1.0, 0.0, 0.0], observe, noise, seed=k)
                grasps = opening_grasps(ObjectObservation(look.cloud, look.centre, look.camera_eyes), k, joint)
                for point, normal, direction in grasps:
                    before = robot.observe(point, normal).cloud
                    pulled = robot.gripper.pull(point, normal, direction, 0.25)
                    if pulled.observed.grasped and pulled.observed.gripper_displacement_m > 0.05:
                        break
                else:
                    continue
                after = robot.observe(point, normal).cloud
                name = f"{len(records):03d}"
                for tag, cloud in (("before", before), ("after", after)):
                    xyz, rgb = _crop(cloud, point)
                    write_ply(OUT / "interactions" / f"{name}_{tag}.ply", to_y_up(xyz), rgb)
                obs = pulled.observed
                records.append({"before": f"{name}_before.ply", "after": f"{name}_after.ply",
                                "contact_before": to_y_up(obs.contact_before)[0].round(5).tolist(),
                                "contact_after": to_y_up(obs.contact_after)[0].round(5).tolist()})
                truth.append({"name": joint.name, "joint_type": joint.joint_type,
                              "axis": to_y_up(joint.axis)[0].round(5).tolist(),
                              "pivot": to_y_up(joint.pivot)[0].round(5).tolist(),
                              "state": round(float(pulled.truth.joint_deltas[joint.name]), 5)})
    doc = {"format_version": 1, "up": "y", "interactions": records}
    (OUT / "interactions" / "interactions.json").write_text(json.dumps(doc, indent=1) + "\n")
    (OUT / "truth.json").write_text(json.dumps({"frame": "y up, metres, radians", "joints": truth}, indent=1) + "\n")
    print(f"wrote {OUT}: scan {len(scan):,} points, {len(records)} interactions")


if __name__ == "__main__":
    main()
