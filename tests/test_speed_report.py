"""benchmarks/speed_report.py: results/speed/speed.md rebuilt from the speed records, the targets first."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

from conftest import load_benchmark

RESULTS = Path(__file__).resolve().parents[1] / "results"


def _row(stage: str, seconds: float, calls: int) -> dict:
    return {"stage": stage, "depth": stage.count(" / "), "seconds": seconds, "calls": calls,
            "ms_per_call": 1000 * seconds / calls, "share": 0.0}


def test_one_observed_interaction_is_two_observations_a_pull_and_an_estimate():
    """10 estimates of 0.4 s, 20 observations of 0.1 s holding 3 renders of 0.03 s each, 20 pulls of
    0.01 s: an interaction costs 0.4 + 2 × 0.1 + 0.01 s, of which 2 × 3 × 0.03 + 0.01 s renders and pull."""
    report = load_benchmark("speed_report")
    rows = [_row("run", 20.0, 1), _row("run / interaction", 15.0, 1),
            _row("run / interaction / estimate", 4.0, 10), _row("run / interaction / observe", 2.0, 20),
            _row("run / interaction / observe / renders", 1.8, 60), _row("run / interaction / pull physics", 0.2, 20)]
    one = report.interaction_cost({"rows": rows})
    assert abs(one["seconds"] - 0.61) < 1e-12 and abs(one["renders_and_physics_s"] - 0.19) < 1e-12
    assert abs(one["ratio"] - 0.61 / 0.19) < 1e-12
    assert report.interaction_cost({"rows": rows[:3]}) is None  # no observations timed: nothing to say


def test_views_rendered_side_by_side_count_at_their_wall_time_not_this_process_share():
    """The same interaction with its renders side by side: 20 batches of 0.05 s wall, this process's
    own renders 0.04 s of each; the renders of two observations are 2 × 0.05 s."""
    report = load_benchmark("speed_report")
    rows = [_row("run", 20.0, 1), _row("run / interaction", 15.0, 1),
            _row("run / interaction / estimate", 4.0, 10), _row("run / interaction / observe", 2.0, 20),
            _row("run / interaction / observe / renders side by side", 1.0, 20),
            _row("run / interaction / observe / renders side by side / renders", 0.8, 20),
            _row("run / interaction / pull physics", 0.2, 20), _row("run / scan / renders", 0.5, 10)]
    one = report.interaction_cost({"rows": rows})
    assert abs(one["renders_and_physics_s"] - 0.11) < 1e-12 and abs(one["seconds"] - 0.61) < 1e-12
    assert abs(report.eval_floor(rows)["renders"] - 1.5 / 20.0) < 1e-12  # the scan's alone, and the batches


def test_the_evaluation_floor_leaves_out_every_render_and_estimate_once():
    report = load_benchmark("speed_report")
    rows = [_row("evaluate scene", 100.0, 1), _row("evaluate scene / loop", 80.0, 3),
            _row("evaluate scene / loop / interaction / estimate", 30.0, 50),
            _row("evaluate scene / loop / interaction / estimate / geometric stage", 25.0, 50),
            _row("evaluate scene / loop / interaction / try / observe / renders", 20.0, 300),
            _row("evaluate scene / table II / estimate", 5.0, 10), _row("evaluate scene / table II / fit", 2.0, 5),
            _row("evaluate scene / scan / renders", 3.0, 10)]
    floor = report.eval_floor(rows)
    assert abs(floor["renders"] - 0.23) < 1e-12 and abs(floor["estimates"] - 0.37) < 1e-12
    assert abs(floor["rest"] - 0.40) < 1e-12


def test_the_report_is_rebuilt_from_the_committed_records(tmp_path):
    """Every record of results/speed in a copy: the targets table holds the five targets, each with a
    status; without a record, its line says so instead of failing."""
    report = load_benchmark("speed_report")
    out = tmp_path / "speed"
    shutil.copytree(RESULTS / "speed", out)
    text = report.write(out, RESULTS / "test" / "benchmark_scenes", RESULTS / "val" / "benchmark_scenes")
    assert (out / "speed.md").read_text() == text
    targets = text.split("## The issue's targets")[1].split("\n\n")[1].splitlines()[2:]
    assert len(targets) == 5 and all(line.endswith(("| met |", "| **not met** |")) for line in targets), targets
    seconds = [json.loads(f.read_text())["seconds"] for f in (RESULTS / "test" / "benchmark_scenes").glob("*.json")]
    assert f"{sum(seconds) / 60:.1f} scene-minutes" in targets[-1]
    for name in ("stages.json", "pointnet.json", "geometry.json"):
        (out / name).unlink()
    text = report.write(out, tmp_path / "none", tmp_path / "none")
    targets = text.split("## The issue's targets")[1].split("\n\n")[1].splitlines()[2:]
    assert len(targets) == 3 and all("| no record |" in line for line in targets), targets
    assert "No `geometry.json`." in text and "no per-scene records" in text


def _scene_result(seconds: float, tries: tuple[int, ...], found: int, parts: int) -> dict:
    loops = {name: {"tried": n, "match": {"found": list(range(found if name == "ours" else 1))}}
             for name, n in zip(("ours", "annotation-style", "annotation-style + verifier"), tries)}
    return {"commit": "0" * 40, "result": {"seconds": seconds, "loops": loops, "parts": [{}] * parts}}


def test_the_release_table_gives_each_scene_and_the_whole_at_the_ratio_of_their_seconds(tmp_path):
    """Two scenes evaluated by an older checkout and by this one: 300 against 100 s and 900 against 450
    s; each row's ratio, and the whole's of the summed seconds (1200 / 550)."""
    report = load_benchmark("speed_report")
    folder = tmp_path / "eval_release"
    folder.mkdir()
    rows = []
    for scene, old, new in (("a", 300.0, 100.0), ("b", 900.0, 450.0)):
        (folder / f"{scene}_old.json").write_text(json.dumps(_scene_result(old, (10, 20, 5), 7, 9)))
        (folder / f"{scene}_new.json").write_text(json.dumps(_scene_result(new, (8, 12, 4), 8, 9)))
        rows.append({"scene": scene})
    (folder / "eval_against.json").write_text(json.dumps({"other": "old", "this": "new", "rows": rows}))
    lines = report.release_lines(folder)
    table = [line for line in lines if line.startswith("| ")][1:]  # below the header
    assert table[0] == "| a | 9 | 300 / 35 / 7 | 100 / 24 / 8 | 3.00× |", table
    assert table[1].endswith("| 2.00× |") and table[2] == f"| all | | 1200 s | 550 s | {1200 / 550:.2f}× |"
    assert report.release_lines(tmp_path / "none") == []
