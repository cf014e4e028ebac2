"""benchmarks/eval_speed.py: one scene's evaluation timed stage by stage, and a split's recorded cost."""

from __future__ import annotations

import json
from dataclasses import replace

from conftest import load_benchmark


def test_one_scene_is_timed_stage_by_stage_as_a_worker_evaluates_it(object_scene_factory):
    """A wall cabinet, ours' loop of at most 3 hotspots: every try of the loop is a timed call under it,
    each stage holds its children's time, and the wrapped functions are restored afterwards."""
    import houseditto.eval.benchmark as bench
    from houseditto.pipeline.system import SystemConfig

    eval_speed, original = load_benchmark("eval_speed"), bench.evaluate_scene
    scene = object_scene_factory("wall_cabinet")
    explore = replace(SystemConfig().explore, max_hotspots_tried=3, patience=6, refine_rounds=1)
    cfg = bench.BenchmarkConfig(system=replace(SystemConfig(), explore=explore), baselines=False, precision_top_n=2)
    rows, result = eval_speed.profile_scene(scene, cfg)
    assert bench.evaluate_scene is original
    by = {r["stage"]: r for r in rows}
    assert rows[0]["stage"] == "evaluate scene" and rows[0]["share"] == 1.0
    assert by["evaluate scene / loop"]["calls"] == 1 and "evaluate scene / table II" in by
    tries = by["evaluate scene / loop / interaction / try"]
    assert tries["calls"] == result["loops"]["ours"]["tried"] >= 1
    for r in rows[1:]:
        parent = by[r["stage"].rsplit(" / ", 1)[0]]
        assert r["seconds"] <= parent["seconds"] + 1e-9, r


def test_split_cost_sums_the_recorded_seconds(tmp_path):
    for k, seconds in enumerate((120.0, 60.0, 30.0)):
        (tmp_path / f"{k:03d}.json").write_text(json.dumps({"seconds": seconds}))
    cost = load_benchmark("eval_speed").split_cost(tmp_path, 2)
    assert cost == {"scenes": 3, "sum_s": 210.0, "workers": 2, "wall_s_if_balanced": 105.0}
