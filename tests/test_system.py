"""The interactive system end to end: one cabinet in, articulated twin out (shipped weights)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import golden_files
from houseditto.app import run_recorded, run_scene
from houseditto.conventions import REVOLUTE, axis_angle_error
from houseditto.errors import InputFileError
from houseditto.pipeline.scene_model import SceneModel

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "recorded_cabinet"
FAST = golden_files.run_config()


@pytest.fixture(scope="module")
def cabinet_run(object_scene_factory, tmp_path_factory):
    """The whole loop on the smallest scene: a base cabinet (a drawer and two doors) against a wall
    (the golden run, :data:`golden_files.GOLDEN_RUN`)."""
    out = tmp_path_factory.mktemp("cabinet_run")
    scene = object_scene_factory(golden_files.GOLDEN_RUN["category"], golden_files.GOLDEN_RUN["seed"])
    summary = run_scene(scene, out, FAST, progress=False)
    return out, summary, scene


def test_cabinet_run_recovers_every_joint(cabinet_run):
    _, summary, _ = cabinet_run
    ev = summary["evaluation"]
    assert ev["true_parts"] == 3 and len(ev["found"]) == 3, ev
    for row in ev["rows"]:
        assert row["type_ok"], row
        assert row["axis_deg"] < 3.0, row
        if row["joint_type"] == REVOLUTE:
            assert row["pos_part_m"] < 0.03, row
    assert max(summary["stats"]["new_part_at_try"]) <= 10  # the affordance map points at the parts first


def test_articulation_json_roundtrip_and_schema(cabinet_run):
    out, _, _ = cabinet_run
    doc = json.loads((out / "articulation.json").read_text())
    assert doc["format_version"] == 1 and doc["units"] == {"length": "m", "angle": "rad"}
    model = SceneModel.load(out)
    assert len(model.parts) == len(doc["parts"]) >= 3
    for p, d in zip(model.parts, doc["parts"]):
        assert np.allclose(p.axis, d["axis"], atol=1e-6) and abs(np.linalg.norm(p.axis) - 1) < 1e-5
        assert p.range[0] <= 0.0 <= p.range[1] and p.range[1] - p.range[0] >= abs(p.opened_state) - 1e-9 > 0.0
        assert len(p.segment_xyz) == d["segment_points"] > 50
    assert (out / "report.md").read_text().count("| part") >= 1


def test_outputs_match_the_golden_files(cabinet_run):
    """The run's rounded articulation.json and scene.urdf match tests/golden/ (regenerate with
    ``python tests/golden_files.py`` after an intended change)."""
    out, _, _ = cabinet_run
    for name, text in golden_files.rounded_outputs(out).items():
        golden = (golden_files.GOLDEN / name).read_text()
        diff = golden_files.differences(text, golden)
        assert not diff, f"{name}: " + "; ".join(diff[:5])


def test_the_same_seed_gives_identical_outputs(cabinet_run, tmp_path):
    out, _, scene = cabinet_run
    run_scene(scene, tmp_path, FAST, progress=False)
    for name in ("articulation.json", "scene.urdf", "hotspots.json"):
        first, second = (d / name for d in (out, tmp_path))
        if name == "articulation.json":
            strip = [json.loads(f.read_text()) for f in (first, second)]
            for doc in strip:
                doc["stats"].pop("timings_s")
            assert strip[0] == strip[1]
        else:
            assert first.read_text() == second.read_text(), name
    assert (out / "segments.npz").read_bytes() == (tmp_path / "segments.npz").read_bytes()


def test_golden_comparison_sees_a_moved_axis_and_a_missing_part():
    text = '{"parts": [{"axis": [0.0, 0.0, 1.0]}]}'
    assert not golden_files.differences(text.replace("1.0", "0.9995"), text)
    assert golden_files.differences(text.replace("1.0", "0.99"), text)
    assert golden_files.differences('{"parts": []}', text)


def test_urdf_reloads_and_moves_onto_the_observed_cloud(cabinet_run):
    """Reload scene.urdf in PyBullet, set each joint to its last observed state: the part's points,
    carried by the link, land on the cloud observed at that state."""
    import pybullet as pb
    from scipy.spatial import cKDTree

    from houseditto.conventions import quat_to_matrix

    out, _, _ = cabinet_run
    model = SceneModel.load(out)
    cid = pb.connect(pb.DIRECT)
    try:
        body = pb.loadURDF(str(out / "scene.urdf"), useFixedBase=True, physicsClientId=cid)
        names = {pb.getJointInfo(body, j, physicsClientId=cid)[1].decode(): j
                 for j in range(pb.getNumJoints(body, physicsClientId=cid))}
        assert len(names) == len(model.parts)
        for p in model.parts:
            j = names[f"joint_{p.id}"]
            info = pb.getJointInfo(body, j, physicsClientId=cid)
            assert info[2] == (pb.JOINT_REVOLUTE if p.joint_type == REVOLUTE else pb.JOINT_PRISMATIC)
            assert info[8] <= p.opened_state + 1e-4 and p.opened_state <= info[9] + 1e-4
            pb.resetJointState(body, j, 0.0, physicsClientId=cid)
            closed = pb.getLinkState(body, j, computeForwardKinematics=True, physicsClientId=cid)
            pb.resetJointState(body, j, p.opened_state, physicsClientId=cid)
            opened = pb.getLinkState(body, j, computeForwardKinematics=True, physicsClientId=cid)
            r0, r1 = quat_to_matrix(closed[5]), quat_to_matrix(opened[5])
            local = (p.segment_xyz - np.asarray(closed[4])) @ r0
            moved = local @ r1.T + np.asarray(opened[4])
            d = cKDTree(p.opened_xyz).query(moved)[0]
            assert np.median(d) < 0.02, (p.id, p.joint_type, float(np.median(d)))
            pb.resetJointState(body, j, 0.0, physicsClientId=cid)
    finally:
        pb.disconnect(cid)


def test_recorded_example_in_millimetres_on_a_tilted_floor_is_levelled_and_given_back(tmp_path):
    """The committed real-world-style example (noisy scan, hand interactions, y up), re-expressed in
    millimetres with the floor tilted 3° and offset: ``--level`` finds every part, and
    ``input_frame.json`` gives their axes back in that frame."""
    from houseditto.scan_io import from_z_up, read_cloud_file, to_z_up, write_ply

    a = np.deg2rad(3.0)
    tilt = np.array([[np.cos(a), 0.0, np.sin(a)], [0.0, 1.0, 0.0], [-np.sin(a), 0.0, np.cos(a)]])

    def sensor(xyz_y_up):  # metres, y up → the tilted, offset millimetre frame (still y up)
        return from_z_up((to_z_up(np.asarray(xyz_y_up, np.float64), "y") @ tilt.T + [0.3, 0.2, 0.5]) * 1000.0, "y")

    scan = read_cloud_file(EXAMPLE / "scan.ply", "z")
    write_ply(tmp_path / "scan.ply", sensor(scan.xyz).astype(np.float32), scan.rgb)
    doc = json.loads((EXAMPLE / "interactions" / "interactions.json").read_text())
    (tmp_path / "rec").mkdir()
    for rec in doc["interactions"]:
        for key in ("before", "after"):
            c = read_cloud_file(EXAMPLE / "interactions" / rec[key], "z")
            write_ply(tmp_path / "rec" / rec[key], sensor(c.xyz).astype(np.float32), c.rgb)
            rec[f"contact_{key}"] = sensor([rec[f"contact_{key}"]])[0].tolist()
            if f"eyes_{key}" in rec:
                rec[f"eyes_{key}"] = sensor(rec[f"eyes_{key}"]).tolist()
    (tmp_path / "rec" / "interactions.json").write_text(json.dumps(doc))
    out = tmp_path / "out"
    summary = run_recorded(tmp_path / "scan.ply", tmp_path / "rec", out, up="y", progress=False, level=True)
    truth = json.loads((EXAMPLE / "truth.json").read_text())["joints"]
    back = json.loads((out / "input_frame.json").read_text())
    assert summary["headline"]["parts found"] == len(truth) == 3 and back["frame"]["scale"] == pytest.approx(1e-3)
    model = SceneModel.load(out)
    assert min(float(np.min(p.pivot[2])) for p in model.parts) > -0.05  # the levelled frame: floor at z = 0
    for t in truth:  # the truth's axis in the tilted sensor frame (directions: rotated, not shifted or scaled)
        axis = from_z_up(to_z_up(np.asarray(t["axis"])[None], "y") @ tilt.T, "y")[0]
        err = min(np.rad2deg(axis_angle_error(np.asarray(p["axis"]), axis)) for p in back["parts"]
                  if p["joint_type"] == t["joint_type"])
        assert err < 5.0, (t["name"], err)
    assert (out / "scene.urdf").exists() and (out / "viewer.html").exists()


def test_recorded_input_errors_name_the_file(tmp_path):
    from houseditto.pipeline.recorded import load_interactions

    (tmp_path / "interactions.json").write_text('{"format_version": 1, "interactions": [{"before": "a.ply"}]}')
    with pytest.raises(InputFileError, match=r"interaction 0: missing required key\(s\) \['after', 'contact_before'"):
        load_interactions(tmp_path)
    rec = {"before": "a.ply", "after": "b.ply", "contact_before": [0, 0, 1], "contact_after": [0, 0.1, 1]}
    (tmp_path / "interactions.json").write_text(json.dumps({"format_version": 1, "interactions": [rec]}))
    with pytest.raises(InputFileError, match=r"a\.ply"):
        load_interactions(tmp_path)
    # a typo is an error, not a silently dropped key
    (tmp_path / "interactions.json").write_text(json.dumps({"format_version": 1, "interactions": [
        {**rec, "eyes_befor": [[0, 0, 1]]}]}))
    with pytest.raises(InputFileError, match=r"interaction 0: unknown key\(s\) \['eyes_befor'\]"):
        load_interactions(tmp_path)
    (tmp_path / "interactions.json").write_text("{oops")
    with pytest.raises(InputFileError, match=r"interactions\.json: not valid JSON"):
        load_interactions(tmp_path)
    doc = json.loads((EXAMPLE / "interactions" / "interactions.json").read_text())
    for rec in doc["interactions"]:
        rec["before"], rec["after"] = (str(EXAMPLE / "interactions" / rec[k]) for k in ("before", "after"))
    doc["interactions"][0]["eyes_before"] = [[0.0, 1.0, 2.0]]
    doc["interactions"][0]["contact_path"] = [[0.0, 1.0, 2.0], [0.5, 1.0, 2.5]]
    (tmp_path / "interactions.json").write_text(json.dumps(doc))
    # y up: the camera positions and the hand's path are turned z up like the clouds; the others carry none
    loaded = load_interactions(tmp_path)
    assert loaded[0].before.eyes.tolist() == [[0.0, -2.0, 1.0]] and loaded[0].after.eyes is None
    assert loaded[0].contact_path.tolist() == [[0.0, -2.0, 1.0], [0.5, -2.5, 1.0]] and loaded[1].contact_path is None
    doc["interactions"][0]["eyes_before"] = [[0.0, 1.0]]
    (tmp_path / "interactions.json").write_text(json.dumps(doc))
    with pytest.raises(InputFileError, match=r"interaction 0: eyes_before\[0\] must be a list of 3 numbers"):
        load_interactions(tmp_path)


def test_cli_run_needs_both_scan_and_interactions(tmp_path):
    r = subprocess.run([sys.executable, "-m", "houseditto.cli", "run", "--scan", str(EXAMPLE / "scan.ply"),
                        "--out", str(tmp_path)],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "go together" in r.stderr and "Traceback" not in r.stderr


def test_view_of_an_output_folder_names_parts_and_shows_degrees(cabinet_run, tmp_path):
    from houseditto.cli import main

    out, _, _ = cabinet_run
    page_path, png = tmp_path / "twin.html", tmp_path / "twin.png"
    assert main(["--quiet", "view", str(out), "--out", str(page_path), "--png", str(png)]) == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 20_000
    page = page_path.read_text()
    assert "door 0" in page or "door 1" in page or "door 2" in page
    assert "°)" in page and "drawer" in page and "https://" not in page
