"""Benchmark metrics against hand-computed cases (Tables I and II aggregation, part matching)."""

from __future__ import annotations

import numpy as np
import pytest

from houseditto.eval.scene_match import match_parts, part_errors
from houseditto.eval.tables import benchmark_markdown, coverage, tables
from houseditto.pipeline.scene_model import DiscoveredPart
from houseditto.types import JointSpec


def test_coverage_thresholds():
    c = coverage(np.array([0.06, 0.03, np.deg2rad(20), np.deg2rad(40), np.deg2rad(10)]),
                 ["prismatic", "prismatic", "revolute", "revolute", "revolute"])
    assert c["prismatic"] == 0.5
    assert c["revolute_15"] == pytest.approx(2 / 3) and c["revolute_30"] == pytest.approx(1 / 3)
    assert (c["n_prismatic"], c["n_revolute"]) == (2, 3)


def _scene(hits, tried, ann_hits, ann_tried, opening, found, predicted):
    parts = [{"name": "a", "joint_type": "prismatic", "category": "drawer_chest"},
             {"name": "b", "joint_type": "revolute", "category": "pantry"}]
    row = {"part": 0, "truth": 1, "joint_type": "revolute", "category": "pantry", "type_ok": True, "axis_deg": 1.0,
           "pos_part_m": 0.01, "pos_line_m": 0.005}
    t2 = {"iou": 0.9, "axis_deg": 2.0, "type_ok": True, "joint_type": "revolute", "state_err": 1.0,
          "pos_part_m": 0.02, "pos_line_m": 0.01, "category": "pantry"}
    return {"parts": parts, "ours": {"tried": tried, "hits": hits, "open_explore": [0.0, opening],
                                     "open_all": [0.1, opening + 0.3],
                                     "match": {"rows": [row] * found, "found": list(range(found)),
                                               "predicted_parts": predicted}},
            "annotation": {"tried": ann_tried, "hits": ann_hits, "opening": [0.0, 0.0]},
            "table2": {**{k: [t2] for k in ("ScrewNet-style", "ours w/o refinement", "ours w/o heatmaps",
                                            "classical geometric fit")},
                       "ours, every round": [t2, {**t2, "iou": 0.7}]}}


def test_tables_aggregate_over_scenes():
    t = tables([_scene(3, 4, 1, 4, np.deg2rad(20), 1, 2), _scene(1, 6, 0, 6, np.deg2rad(10), 1, 1)])
    assert t["table1"]["ours"]["precision"] == pytest.approx(0.4)  # (3 + 1) / (4 + 6)
    assert t["table1"]["annotation-style affordance"]["precision"] == pytest.approx(0.1)
    assert t["table1"]["ours w/o refinement"]["prismatic"] == 0.0 and t["table1"]["ours"]["prismatic"] == 1.0
    assert t["table1"]["ours w/o refinement"]["revolute_15"] == 0.5  # 20° yes, 10° no
    assert t["table1"]["ours"]["revolute_15"] == 1.0 and t["table1"]["ours"]["revolute_30"] == 0.5  # 37°, 27°
    assert t["discovery"] == {"true_parts": 4, "found": 2, "predicted": 3, "recall": 0.5, "precision": 2 / 3}
    assert t["table2"]["ours"]["revolute_axis_deg_mean"] == 1.0
    assert t["table2"]["ours"]["iou"] == pytest.approx(0.8)  # every round of ours, not its first interaction
    assert t["table2"]["ours w/o refinement"]["iou"] == pytest.approx(0.9)
    md = benchmark_markdown(t, {"scenes": 2, "source": "test", "machine": "x", "minutes": 1.0, "command": "c"})
    assert "| ours | 0.40 | 1.00 | 1.00 | 0.50 |" in md and "ScrewNet-style (paper)" in md


def test_match_parts_by_segment_majority_and_errors():
    scan = np.array([[0, 0, 0], [0, 0.01, 0], [1, 0, 0], [1, 0.01, 0]], float)
    part_index = np.array([0, 0, -1, 1])
    seg = lambda pts: DiscoveredPart(0, "revolute", np.array([0, 0, 1.0]), np.zeros(3), (0, 1),  # noqa: E731
                                     np.asarray(pts, np.float32), np.asarray(pts, np.float32), 1.0, "geometry")
    # the second segment is half on part 1 (enough), the third on nothing
    assert match_parts([seg(scan[:2]), seg(scan[2:]), seg([[5, 5, 5]])], scan, part_index) == [0, 1, -1]
    joint = JointSpec("j", 0, "o", "pantry", "revolute", np.array([0, 0, 1.0]), np.array([0.1, 0, 0]), 0, 1, "l", 0,
                      np.array([0.3, 0, 0.5]))
    row = part_errors(seg(scan[:2]), joint, diagonal=2.0)
    assert row["axis_deg"] == pytest.approx(0.0) and row["pos_part_m"] == pytest.approx(0.1)
    assert row["pos_part_norm"] == pytest.approx(0.05) and row["type_ok"]


def test_eval_runs_scenes_in_two_workers_and_resumes(object_scene_factory, tmp_path):
    """The benchmark end to end on two one-object scenes, two worker processes; a rerun resumes."""
    import json
    import time
    from dataclasses import replace

    from houseditto.eval.benchmark import BenchmarkConfig, run_benchmark
    from houseditto.pipeline.system import SystemConfig

    fast = replace(SystemConfig(), explore=replace(SystemConfig().explore, max_hotspots_tried=15, patience=8))
    cfg = BenchmarkConfig(system=fast)
    scenes = [object_scene_factory("base_cabinet", 0), object_scene_factory("wall_cabinet", 0)]
    t = run_benchmark(scenes, tmp_path, cfg, command="test", progress=False, workers=2)
    d = t["discovery"]
    assert d["true_parts"] >= 4 and d["recall"] >= 0.75, d
    t1 = t["table1"]
    assert 0.5 <= t1["ours"]["precision"] <= 1.0
    assert t1["ours"]["revolute_30"] >= t1["ours w/o refinement"]["revolute_30"]
    assert t["table2"]["ours"]["revolute_axis_deg_mean"] < 3.0, t["table2"]["ours"]
    files = sorted((tmp_path / "benchmark_scenes").glob("*.json"))
    assert len(files) == 2 and all(json.loads(f.read_text())["seconds"] > 0 for f in files)
    assert "Table I" in (tmp_path / "benchmark.md").read_text()
    start = time.perf_counter()
    again = run_benchmark(scenes, tmp_path, cfg, command="test", progress=False, workers=2)
    assert time.perf_counter() - start < 10 and again["table1"] == t1


def test_resume_key_changes_with_settings_and_weight_contents(tmp_path):
    """A stored scene result is reused only for the same config and the same weight files' bytes."""
    from dataclasses import replace

    from houseditto.eval.benchmark import BenchmarkConfig, config_digest

    w = tmp_path / "annotation.pt"
    w.write_bytes(b"one")
    cfg = BenchmarkConfig(annotation_weights=str(w))
    d = config_digest(cfg)
    assert config_digest(BenchmarkConfig(annotation_weights=str(w))) == d
    assert config_digest(replace(cfg, system=replace(cfg.system, seed=1))) != d
    w.write_bytes(b"two")  # same path, new weights
    assert config_digest(cfg) != d


def test_target_lines_say_met_or_by_how_much():
    from houseditto.eval.tables import target_lines

    t = {"table1": {"ours": {"precision": 0.75, "prismatic": 0.95, "revolute_30": float("nan")}},
         "table2": {"ours": {"iou": 0.91, "prismatic_axis_deg_mean": 2.5, "revolute_axis_deg_mean": 0.5,
                             "revolute_pos_part_m_mean": 0.01}}}
    rows = {r.split(" | ")[0].strip("| "): r for r in target_lines(t)[2:]}
    assert "missed by 0.05" in rows["hotspot precision"]
    assert rows["coverage prismatic"].endswith("| met |") and rows["mobile IoU"].endswith("| met |")
    assert "no such parts" in rows["coverage revolute > 30°"]
    assert "missed by 0.5" in rows["prismatic axis (°)"] and rows["revolute axis (°)"].endswith("| met |")
