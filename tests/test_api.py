"""The Python API (houseditto.api) on the recorded cabinet example: a person's scan and pulls."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from houseditto.api import estimate_joint, scan_hotspots
from houseditto.conventions import PRISMATIC, REVOLUTE, axis_angle_error
from houseditto.scan_io import read_cloud_file, to_z_up

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "recorded_cabinet"


def _pull(i: int) -> dict:
    rec = json.loads((EXAMPLE / "interactions" / "interactions.json").read_text())["interactions"][i]
    clouds = {k: read_cloud_file(EXAMPLE / "interactions" / rec[k], "y") for k in ("before", "after")}
    contacts = {k: to_z_up(np.asarray(rec[k], np.float64)[None], "y")[0] for k in ("contact_before", "contact_after")}
    return {"before_xyz": clouds["before"].xyz, "after_xyz": clouds["after"].xyz,
            "before_rgb": clouds["before"].rgb, "after_rgb": clouds["after"].rgb, **contacts}


def test_estimate_joint_recovers_the_drawer_and_the_door_of_two_hand_pulls():
    truth = json.loads((EXAMPLE / "truth.json").read_text())["joints"]
    for i, (kind, tol_deg) in enumerate(((PRISMATIC, 2.5), (REVOLUTE, 2.5))):
        est = estimate_joint(**_pull(i))
        axis = to_z_up(np.asarray(truth[i]["axis"], np.float64)[None], "y")[0]
        assert est.joint_type == kind == truth[i]["joint_type"]
        assert np.degrees(axis_angle_error(est.axis, axis)) < tol_deg
        assert est.state > 0  # turned to the opening the contact shows
    grey = estimate_joint(**{k: v for k, v in _pull(0).items() if not k.endswith("rgb")})  # no colour given
    assert grey.joint_type == PRISMATIC


def test_scan_hotspots_reads_a_y_up_scan_and_finds_where_the_person_pulled():
    found = scan_hotspots(EXAMPLE / "scan.ply", up="y")
    assert len(found.scores) == len(found.scan) and 0.0 <= found.scores.min() <= found.scores.max() <= 1.0
    assert found.hotspots, "no hotspot on a cabinet with a drawer and a door"
    pulled = np.array([_pull(i)["contact_before"] for i in range(2)])
    nearest = np.linalg.norm(np.array([h.point for h in found.hotspots])[:, None] - pulled[None], axis=2).min(axis=0)
    assert (nearest < 0.25).any(), nearest


def test_the_hands_path_reaches_the_geometric_stage():
    from scipy.spatial.transform import Rotation

    truth = json.loads((EXAMPLE / "truth.json").read_text())["joints"][1]
    axis, pivot = (to_z_up(np.asarray(truth[k], np.float64)[None], "y")[0] for k in ("axis", "pivot"))
    pull = _pull(1)
    c0, c1 = pull["contact_before"], pull["contact_after"]
    # the hand's path about the true hinge, from the contact before to the contact after
    turn = np.arctan2(np.dot(np.cross(c0 - pivot, c1 - pivot), axis), np.dot(c0 - pivot, c1 - pivot))
    path = pivot + Rotation.from_rotvec(np.outer(np.linspace(0.0, turn, 17), axis)).apply(c0 - pivot)
    assert np.linalg.norm(path[-1] - c1) < 0.01  # the recorded contact lies on that arc
    without = estimate_joint(**pull)
    held = estimate_joint(**pull, contact_path=path)
    assert held.swept_arc and not without.swept_arc and held.joint_type == REVOLUTE
    # this fit already agrees with the arc within the hand's 5 mm: it stands
    assert np.degrees(axis_angle_error(held.axis, axis)) < 0.6
    # a hand that says the door turned about a hinge tilted 25° about the chord (its points off the fitted
    # hinge's plane by ~1 cm, past the 5 mm tolerance): its arc bows too little to pin a hinge (1 mm over
    # its bow tilts it more than 2°), so it makes the part a hinge and leaves the fit's axis as it is ...
    tilt = Rotation.from_rotvec(np.deg2rad(25.0) * (c1 - c0) / np.linalg.norm(c1 - c0))
    tilted = c0 + tilt.apply(path - c0)
    other = estimate_joint(**pull, contact_path=tilted)
    assert other.swept_arc and other.arc_tilt_deg > 2.0
    assert np.degrees(axis_angle_error(other.axis, held.axis)) < 1e-6
    # ... and an arm that knows its hand to 0.1 mm is believed over the clouds
    from houseditto.models.articulation import ArticulationNet
    from houseditto.pipeline.articulation import ArticulationEstimator
    from houseditto.pipeline.geometric import GeometryConfig
    from houseditto.pipeline.system import SystemConfig

    net = ArticulationNet.from_checkpoint(SystemConfig().articulation_weights)
    exact = ArticulationEstimator(net, net.inputs.n_points, GeometryConfig(contact_arc_floor_m=0.0001))
    believed = estimate_joint(**pull, contact_path=tilted, estimator=exact)
    assert believed.arc_tilt_deg < 0.5 and np.degrees(axis_angle_error(believed.axis, tilt.apply(axis))) < 0.1
