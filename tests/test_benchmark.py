"""The benchmark: Tables I and II against hand-computed cases, bootstrap intervals, part matching,
the aggregate rebuilt from per-scene files, portable digests, and one tiny end-to-end run (local pool
and Ray side by side)."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import threading
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from houseditto.eval.bootstrap import BootstrapConfig, SceneBootstrap
from houseditto.eval.markdown import benchmark_markdown, target_lines
from houseditto.eval.provenance import RESULT_FORMAT, config_digest, portable_name
from houseditto.eval.report import report_meta, write_report
from houseditto.eval.scene_match import match_parts, part_errors
from houseditto.eval.tables import TABLE_I_METHODS, coverage, tables
from houseditto.pipeline.scene_model import DiscoveredPart
from houseditto.types import JointSpec

ROOT = Path(__file__).resolve().parents[1]


def same(a, b) -> bool:
    """Equal as JSON (NaN equals NaN: a coverage with no such parts is NaN on both sides)."""
    return json.dumps(a, sort_keys=True) == json.dumps(b, sort_keys=True)


LOOPS = ("ours", "annotation-style", "annotation-style + verifier")


def test_coverage_thresholds():
    c = coverage(np.array([0.06, 0.03, np.deg2rad(20), np.deg2rad(40), np.deg2rad(10)]),
                 ["prismatic", "prismatic", "revolute", "revolute", "revolute"])
    assert c["prismatic"] == 0.5
    assert c["revolute_15"] == pytest.approx(2 / 3) and c["revolute_30"] == pytest.approx(1 / 3)
    assert (c["n_prismatic"], c["n_revolute"]) == (2, 3)


def _scene(hits, tried, loop_hits, loop_tried, opening, found, predicted, digest="d", ious=(0.9, 0.7)):
    """A synthetic per-scene result: a drawer (never opened) and a door opened ``opening`` rad by
    exploration and 0.3 rad more by refinement; every loop alike, the annotation ones with no hits."""
    parts = [{"name": "a", "joint_type": "prismatic", "category": "drawer_chest"},
             {"name": "b", "joint_type": "revolute", "category": "pantry"}]
    row = {"part": 0, "truth": 1, "joint_type": "revolute", "category": "pantry", "type_ok": True, "axis_deg": 1.0,
           "pos_part_m": 0.01, "pos_line_m": 0.005}
    t2 = {"iou": ious[0], "axis_deg": 2.0, "type_ok": True, "joint_type": "revolute", "state_err": 1.0,
          "pos_part_m": 0.02, "pos_line_m": 0.01, "category": "pantry"}

    def loop(h):
        return {"tried": loop_tried, "hits": h, "open_explore": [0.0, opening], "open_all": [0.0, opening + 0.3],
                "match": {"rows": [row] * found, "found": list(range(found)), "predicted_parts": predicted}}

    return {"format_version": RESULT_FORMAT, "scene": "s", "parts": parts, "config_digest": digest,
            "provenance": {"config_digest": digest, "commit": "abc", "machine": "m", "command": "c", "date": "t",
                           "source": "split val, scenes 0-1", "executor": "local",
                           "weights": {"w": {"name": "houseditto/checkpoints/x.pt", "sha256": "0" * 64}}},
            "precision_at_n": {"n": 4, "lists": {k: {"tried": tried, "hits": hits if k == "ours" else 0,
                                                     "opening": [0.0, 0.0]} for k in LOOPS}},
            "loops": {k: loop(loop_hits if k == "ours" else 0) for k in LOOPS},
            "table2": {**{k: [t2] for k in ("ScrewNet-style", "ours w/o refinement", "ours w/o heatmaps",
                                            "classical geometric fit")},
                       "ours, every round": [t2, {**t2, "iou": ious[1]}]}, "seconds": 60.0}


def test_tables_aggregate_over_scenes_with_both_definitions():
    t = tables([_scene(3, 4, 2, 8, np.deg2rad(20), 1, 2), _scene(1, 6, 1, 2, np.deg2rad(10), 1, 1)])
    t1 = t["table1"]
    assert list(t1) == list(TABLE_I_METHODS)
    assert t1["ours"]["precision"] == pytest.approx(0.4) and t1["ours"]["precision_tried"] == 10  # (3+1)/(4+6)
    assert t1["ours"]["loop_hit_rate"] == pytest.approx(0.3) and t1["ours"]["loop_tried"] == 10  # (2+1)/(8+2)
    assert t1["annotation-style map, same loop"]["precision"] == 0.0  # the same N, its own list
    assert t1["ours w/o refinement"]["prismatic"] == 0.0 and t1["ours w/o refinement"]["revolute_15"] == 0.5
    assert t1["ours"]["revolute_15"] == 1.0 and t1["ours"]["revolute_30"] == 0.5  # 37°, 27°
    d = t["discovery"]["ours"]
    assert (d["true_parts"], d["found"], d["predicted"]) == (4, 2, 3)
    assert d["recall"] == 0.5 and d["precision"] == pytest.approx(2 / 3)
    ours = t["table2"]["ours"]
    assert ours["revolute_axis_deg_mean"] == 1.0 and ours["n"] == 2
    assert ours["iou_explore"] == pytest.approx(0.9) and ours["iou_every_round"] == pytest.approx(0.8)
    assert (ours["n_explore"], ours["n_every_round"]) == (2, 4) and "iou" not in ours
    assert t["table2"]["ScrewNet-style"]["iou_explore"] == pytest.approx(0.9)
    for row in (*t1.values(), *t["table2"].values(), d):  # every headline carries an interval around it
        for key, (lo, hi) in row["ci"].items():
            assert lo <= row[key] + 1e-12 and row[key] <= hi + 1e-12, key


def test_a_run_without_baselines_reports_ours_rows_only():
    scenes = [_scene(3, 4, 2, 8, np.deg2rad(20), 1, 2), _scene(1, 6, 1, 2, np.deg2rad(10), 1, 1)]
    for r in scenes:
        for k in [k for k in r["loops"] if k != "ours"]:
            del r["loops"][k], r["precision_at_n"]["lists"][k]
    t = tables(scenes)
    assert list(t["table1"]) == ["ours w/o refinement", "ours"] and list(t["discovery"]) == ["ours"]
    assert t["table1"]["ours"]["precision"] == pytest.approx(0.4)


def test_bootstrap_resamples_scenes_with_a_fixed_seed():
    b = SceneBootstrap(2, BootstrapConfig(resamples=2000, seed=0))
    v, lo, hi = b.ratio([1, 0], [1, 1])  # one scene all hits, one none: resamples give 0, 0.5 or 1
    assert v == 0.5 and (lo, hi) == (0.0, 1.0)
    assert b.ratio([2, 2], [4, 4]) == (0.5, 0.5, 0.5)
    assert SceneBootstrap(2).ratio([3, 1], [4, 6]) == b.ratio([3, 1], [4, 6])  # the same seed, the same interval
    v, lo, hi = SceneBootstrap(20).ratio(np.arange(20) % 2, np.ones(20))
    assert v == 0.5 and 0.2 <= lo < 0.5 < hi <= 0.8  # binomial(20, ½) / 20: sd 0.11
    assert np.isnan(b.ratio([0, 0], [0, 0])[0])


def test_markdown_prints_intervals_n_and_provenance():
    results = [_scene(3, 4, 2, 8, np.deg2rad(20), 1, 2), _scene(1, 6, 1, 2, np.deg2rad(10), 1, 1)]
    t, meta = tables(results), report_meta(results)
    md = benchmark_markdown(t, meta)
    assert "| ours | 0.40 [" in md and "(10) |" in md  # precision at N with its interval and N
    assert "mobile IoU, per exploration interaction" in md and "mobile IoU, every round" in md
    assert "0.800 [" in md and "0.900 [" in md  # ours' IoU, both definitions
    assert "Commit: `abc`" in md and "houseditto/checkpoints/x.pt" in md and "ScrewNet-style (paper)" in md
    assert "N = 4 per scene" in md and "2000 resamples of the 2 scenes" in md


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


def _write_scenes(out: Path, results: list[dict]) -> None:
    (out / "benchmark_scenes").mkdir(parents=True, exist_ok=True)
    for i, r in enumerate(results):
        (out / "benchmark_scenes" / f"{i:03d}.json").write_text(json.dumps(r))


def test_report_only_rebuilds_from_scene_files_and_refuses_a_mix(tmp_path, capsys):
    from houseditto.cli import main

    results = [_scene(3, 4, 2, 8, np.deg2rad(20), 1, 2), _scene(1, 6, 1, 2, np.deg2rad(10), 1, 1)]
    _write_scenes(tmp_path, results)
    assert main(["eval", "--report-only", str(tmp_path), "--quiet"]) == 0
    rebuilt = json.loads((tmp_path / "benchmark.json").read_text())
    assert rebuilt["table1"]["ours"]["precision"] == pytest.approx(0.4) and rebuilt["meta"]["commit"] == "abc"
    assert rebuilt["meta"]["config_digest"] == "d" and rebuilt["meta"]["scenes"] == 2
    assert (tmp_path / "benchmark.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"  # the tables' picture
    _write_scenes(tmp_path, [*results, _scene(1, 1, 1, 1, 0.0, 0, 0, digest="other")])
    capsys.readouterr()
    assert main(["eval", "--report-only", str(tmp_path), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "2 configs mixed" in err


def test_resume_key_changes_with_settings_and_weight_contents(tmp_path):
    """A stored scene result is reused only for the same config and the same weight files' bytes."""
    from houseditto.eval.benchmark import BenchmarkConfig

    w = tmp_path / "annotation.pt"
    w.write_bytes(b"one")
    cfg = BenchmarkConfig(annotation_weights=str(w))
    d = config_digest(cfg)
    assert config_digest(BenchmarkConfig(annotation_weights=str(w))) == d
    assert config_digest(replace(cfg, system=replace(cfg.system, seed=1))) != d
    assert config_digest(replace(cfg, precision_top_n=7)) != d
    w.write_bytes(b"two")  # same path, new weights
    assert config_digest(cfg) != d


def test_resume_key_changes_with_the_code(tmp_path):
    """Results are the code's: a copy of the package digests the same, one changed byte does not."""
    import houseditto
    from houseditto.eval.provenance import source_digest

    copy = tmp_path / "houseditto"
    shutil.copytree(Path(houseditto.__file__).parent, copy, ignore=shutil.ignore_patterns("__pycache__", "*.pt"))
    assert source_digest(copy) == source_digest()
    (copy / "geometry.py").write_text((copy / "geometry.py").read_text() + "\n")
    assert source_digest(copy) != source_digest()


def test_portable_names_hold_no_absolute_path(tmp_path):
    from houseditto.eval.benchmark import BenchmarkConfig
    from houseditto.eval.provenance import portable_config
    from houseditto.weights import packaged

    assert portable_name(packaged("affordance.pt")) == "houseditto/checkpoints/affordance.pt"
    (tmp_path / "repo" / "runs").mkdir(parents=True)
    (tmp_path / "repo" / "pyproject.toml").write_text("")
    assert portable_name(tmp_path / "repo" / "runs" / "a.pt") == "runs/a.pt"
    assert portable_name(tmp_path / "elsewhere.pt") == "elsewhere.pt"
    assert str(ROOT) not in json.dumps(portable_config(BenchmarkConfig()))


SECOND_CHECKOUT = """
import json, sys
import houseditto.eval.benchmark as b
from houseditto.eval.provenance import config_digest
cfg = b.BenchmarkConfig()
print(json.dumps({"digest": config_digest(cfg), "module": b.__file__}))
def recompute(*a, **k):
    raise SystemExit("recomputed a committed scene")
b.evaluate_scene = recompute
b.run_benchmark([sys.argv[1]], sys.argv[2], cfg, progress=False)
"""


def test_a_second_checkout_computes_the_same_digest_and_resumes(tmp_path):
    """Committed per-scene results, copied with the repository to another folder, are resumed there."""
    from houseditto.assets.apartment import write_object_scene
    from houseditto.eval.benchmark import BenchmarkConfig

    copy = tmp_path / "checkout"
    shutil.copytree(ROOT / "src", copy / "src", ignore=shutil.ignore_patterns("__pycache__", "*_last.pt"))
    shutil.copy(ROOT / "pyproject.toml", copy / "pyproject.toml")
    digest = config_digest(BenchmarkConfig())
    scene = write_object_scene("wall_cabinet", 0, tmp_path / "scene")
    committed = {**_scene(3, 4, 2, 8, 0.5, 1, 2, digest=digest), "scene": "wall_cabinet_0"}
    out = copy / "results" / "val"
    _write_scenes(out, [committed])
    before = (out / "benchmark_scenes" / "000.json").read_text()
    env = {"PYTHONPATH": str(copy / "src"), "PATH": "/usr/bin:/bin"}
    r = subprocess.run([sys.executable, "-c", SECOND_CHECKOUT, str(scene), str(out)], capture_output=True, text=True,
                       env=env, cwd=copy, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    there = json.loads(r.stdout.strip().splitlines()[0])
    assert there["module"].startswith(str(copy)) and there["digest"] == digest
    assert (out / "benchmark_scenes" / "000.json").read_text() == before and (out / "benchmark.md").exists()


def test_target_lines_say_met_or_by_how_much():
    t = {"table1": {"ours": {"precision": 0.75, "prismatic": 0.95, "revolute_30": float("nan")}},
         "table2": {"ours": {"iou_explore": 0.88, "iou_every_round": 0.91, "prismatic_axis_deg_mean": 2.5,
                             "revolute_axis_deg_mean": 0.5, "revolute_pos_part_m_mean": 0.01}}}
    rows = {r.split(" | ")[0].strip("| "): r for r in target_lines(t)[2:]}
    assert "missed by 0.05" in rows["hotspot precision at N"]
    assert rows["coverage prismatic"].endswith("| met |")
    assert "missed by 0.02" in rows["mobile IoU, per exploration interaction"]
    assert rows["mobile IoU, every round"].endswith("| met |")
    assert "no such parts" in rows["coverage revolute > 30°"]
    assert "missed by 0.5" in rows["prismatic axis (°)"] and rows["revolute axis (°)"].endswith("| met |")


# --- end to end: one tiny object scene, local pool and Ray side by side ------------------------------

def _ray_or_reason() -> str:
    """'' when a local Ray instance started (within 30 s), else why not."""
    try:
        import ray
    except ImportError:
        return "ray is not installed (pip install 'houseditto[ray]')"
    t0 = time.perf_counter()
    try:
        ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False, ignore_reinit_error=True)
    except Exception as exc:  # any start failure is a reason to skip, not a test failure
        return f"ray did not start: {exc}"
    if time.perf_counter() - t0 > 30:
        ray.shutdown()
        return "ray took over 30 s to start here"
    return ""


@pytest.fixture(scope="module")
def tiny_runs(tmp_path_factory):
    """One wall cabinet (two doors), loops of at most 4 hotspots and one refinement round, precision at
    N = 4: the local pool (one worker process) and, at the same time, Ray (one task); returns the two
    output folders and tables."""
    from houseditto.assets.apartment import write_object_scene
    from houseditto.eval.benchmark import BenchmarkConfig, run_benchmark
    from houseditto.eval.executors import ExecutorConfig
    from houseditto.pipeline.system import SystemConfig

    root = tmp_path_factory.mktemp("bench")
    scenes = [write_object_scene("wall_cabinet", 0, root / "scene")]
    explore = replace(SystemConfig().explore, max_hotspots_tried=4, patience=8, refine_rounds=1)
    cfg = BenchmarkConfig(system=replace(SystemConfig(), explore=explore), precision_top_n=4)
    reason = _ray_or_reason()
    runs: dict = {"cfg": cfg, "scenes": scenes, "ray_skip": reason}
    thread = None
    if not reason:
        def on_ray():
            runs["ray"] = run_benchmark(scenes, root / "ray", cfg, "test", False, ExecutorConfig("ray", workers=0))

        thread = threading.Thread(target=on_ray)
        thread.start()
    runs["local"] = run_benchmark(scenes, root / "local", cfg, "test", False, ExecutorConfig("local", workers=2))
    if thread is not None:
        thread.join()
        import ray

        ray.shutdown()
    runs["root"] = root
    return runs


def test_eval_end_to_end_on_a_tiny_scene(tiny_runs):
    t, root = tiny_runs["local"], tiny_runs["root"]
    d = t["discovery"]["ours"]
    assert d["true_parts"] == 2 and d["recall"] >= 0.5, d
    t1 = t["table1"]
    assert t1["ours"]["precision_tried"] == 4 and 0.5 <= t1["ours"]["precision"] <= 1.0
    for name in TABLE_I_METHODS:  # every method at the same N, through a loop of its own
        assert t1[name]["precision_tried"] <= 4 and 1 <= t1[name]["loop_tried"] <= 4
    assert t1["ours"]["revolute_30"] >= t1["ours w/o refinement"]["revolute_30"]
    ours = t["table2"]["ours"]
    assert ours["revolute_axis_deg_mean"] < 3.0 and 0.5 < ours["iou_every_round"] <= 1.0, ours
    stored = json.loads((root / "local" / "benchmark_scenes" / "000.json").read_text())
    assert stored["config_digest"] == config_digest(tiny_runs["cfg"]) and stored["seconds"] > 0
    weights = stored["provenance"]["weights"]
    assert weights["system.affordance_weights"]["name"] == "houseditto/checkpoints/affordance.pt"
    md = (root / "local" / "benchmark.md").read_text()
    assert "Table I" in md and stored["config_digest"] in md


def test_eval_resumes_and_the_report_is_rebuilt_from_the_scene_files(tiny_runs):
    from houseditto.eval.benchmark import run_benchmark
    from houseditto.eval.executors import ExecutorConfig

    out = tiny_runs["root"] / "local"
    before = json.loads((out / "benchmark.json").read_text())
    (out / "benchmark.json").unlink()
    rebuilt = write_report(out)
    assert same(rebuilt, {k: v for k, v in before.items() if k != "meta"})
    scene_files = sorted((out / "benchmark_scenes").glob("*.json"))
    stamps = [(f.stat().st_mtime_ns, f.read_bytes()) for f in scene_files]
    again = run_benchmark(tiny_runs["scenes"], out, tiny_runs["cfg"], "test", False, ExecutorConfig("local", 2))
    assert same(again, tiny_runs["local"])
    assert [(f.stat().st_mtime_ns, f.read_bytes()) for f in scene_files] == stamps  # resumed: nothing recomputed


def test_ray_executor_gives_the_local_pool_results(tiny_runs):
    if tiny_runs["ray_skip"]:
        pytest.skip(tiny_runs["ray_skip"])

    def numbers(folder):
        r = json.loads((tiny_runs["root"] / folder / "benchmark_scenes" / "000.json").read_text())
        return {k: v for k, v in r.items() if k not in ("seconds", "provenance")}

    assert same(numbers("ray"), numbers("local"))
    assert same(tiny_runs["ray"], tiny_runs["local"])


EVAL = """
import sys, pickle
from houseditto.eval.benchmark import run_benchmark
from houseditto.eval.executors import ExecutorConfig
scenes, cfg = pickle.loads(bytes.fromhex(sys.argv[2]))
run_benchmark(scenes, sys.argv[1], cfg, "test", False, ExecutorConfig("local", workers=2))
"""


def test_a_killed_eval_resumes_to_the_straight_runs_results(tiny_runs):
    """SIGKILL mid-scene (the worker and the driver), rerun the same command: the straight run's numbers."""
    import os
    import pickle
    import signal
    import subprocess
    import sys

    from houseditto.eval.benchmark import run_benchmark
    from houseditto.eval.executors import ExecutorConfig

    out = tiny_runs["root"] / "killed"
    job = pickle.dumps((tiny_runs["scenes"], tiny_runs["cfg"])).hex()
    proc = subprocess.Popen([sys.executable, "-c", EVAL, str(out), job], start_new_session=True)
    t0 = time.monotonic()
    while not (out / "benchmark_scenes").exists():  # started: the scene is being evaluated
        assert proc.poll() is None and time.monotonic() - t0 < 300
        time.sleep(0.05)
    time.sleep(2.0)
    os.killpg(proc.pid, signal.SIGKILL)  # the driver and its worker process
    proc.wait()
    assert not list((out / "benchmark_scenes").glob("*.json"))  # killed before the scene finished
    again = run_benchmark(tiny_runs["scenes"], out, tiny_runs["cfg"], "test", False, ExecutorConfig("local", 2))
    assert same(again, tiny_runs["local"])
    assert not list(out.rglob("*.tmp"))


def test_a_loop_answered_from_another_loops_tries_gives_what_trying_them_anew_gives(tmp_path):
    """A scene's loops share their tries under exact sensing (:class:`SharedTries`): a second loop over
    the same hotspots in the other order, answered from the first loop's tries, reports what the same
    loop reports when it pulls and estimates every hotspot again, episode for episode."""
    from houseditto.assets.apartment import write_object_scene
    from houseditto.assets.scene_spec import load_scene
    from houseditto.eval.benchmark import BenchmarkConfig, _run_loop
    from houseditto.eval.recording import SharedTries
    from houseditto.pipeline.affordance_map import predict_affordance
    from houseditto.pipeline.system import SystemConfig, load_affordance, scene_hotspots, scene_regions
    from houseditto.sim.robot import SimRobot

    system = SystemConfig()
    explore = replace(system.explore, max_hotspots_tried=3, refine_rounds=1,
                      coverage=replace(system.explore.coverage, enabled=False))
    cfg = BenchmarkConfig(system=replace(system, explore=explore))
    s = cfg.system
    with SimRobot(load_scene(write_object_scene("wall_cabinet", 0, tmp_path / "scene")), s.scan, s.observe) as sim:
        scan, q_scan = sim.scan(), sim.world.joint_positions()
        scores = predict_affordance(load_affordance(s.affordance_weights), scan, s.block)
        hotspots = scene_hotspots(scan, scores, s)[:3]
        tries, regions = SharedTries(), scene_regions(scan, s)
        first, _ = _run_loop(sim, hotspots, scores, cfg, scan, q_scan, None, regions, tries=tries)
        answered, answered_episodes = _run_loop(sim, hotspots[::-1], scores, cfg, scan, q_scan, None, regions,
                                                tries=tries)
        anew, anew_episodes = _run_loop(sim, hotspots[::-1], scores, cfg, scan, q_scan, None, regions)
    assert first["match"]["found"] and tries.asked == first["tried"] + answered["tried"]
    assert tries.answered >= 2  # the second loop's tries of hotspots the first one tried
    assert answered == anew
    assert len(answered_episodes) == len(anew_episodes)
    for a, b in zip(answered_episodes, anew_episodes):
        assert len(a["pulls"]) == len(b["pulls"]) and len(a["estimates"]) == len(b["estimates"])
        assert all(np.array_equal(x, y) for pa, pb in zip(a["pulls"], b["pulls"]) for x, y in zip(pa, pb))
        for ea, eb in zip(a["estimates"], b["estimates"]):
            assert np.array_equal(ea["estimate"].axis, eb["estimate"].axis)


def test_scenes_go_to_the_workers_largest_first_ties_in_list_order():
    from houseditto.eval.benchmark import largest_first

    assert largest_first([3, 7, 3, 9, 1]) == [3, 1, 0, 2, 4]
    assert largest_first([]) == []
