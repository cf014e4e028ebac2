"""Exploration-driven collection on tiny real runs: both datasets, real positives, exact resume."""

from __future__ import annotations

import json
import shutil
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from conftest import TINY
from houseditto.assets.apartment import write_apartment
from houseditto.assets.scene_spec import load_scene
from houseditto.data.collect import collect
from houseditto.data.datasets import NO_AUGMENT, AffordanceBlocks, ArticulationSamples
from houseditto.data.exploration import relabel
from houseditto.data.stats import dataset_stats, format_stats
from houseditto.data.storage import load_shard
from houseditto.sim.gripper import FloatingBallGripper, PullConfig, pull_directions
from houseditto.sim.world import PyBulletWorld


def _copy_scenes(src, dst, seeds) -> None:
    """Pretend a run on ``dst`` finished ``seeds``: the files a worker leaves behind."""
    (dst / "shards").mkdir(parents=True, exist_ok=True)
    shutil.copy(src / "config.json", dst / "config.json")
    for s in seeds:
        for ext in ("npz", "json"):
            shutil.copy(src / "shards" / f"scene_{s:07d}.{ext}", dst / "shards")


def test_collection_produces_both_datasets(dataset):
    root, _seeds, manifest = dataset
    c = manifest["counts"]
    assert c["scenes"] == 2 and manifest["scene_seeds"]["failed"] == []
    assert c["tries"] == 60 and 0 < c["positive_tries"] < c["tries"]
    assert c["articulation_samples"] >= 2
    blocks = AffordanceBlocks(root, n_points=1024, blocks_per_scene=2, augment=NO_AUGMENT)
    item = blocks[0]
    assert item["points"].shape == (1024, 6) and set(item["labels"].unique().tolist()) <= {-1, 0, 1}
    assert (item["labels"] >= 0).any()
    samples = ArticulationSamples(root, n_points=512, augment=NO_AUGMENT)
    s = samples[0]
    assert s["before"].shape == (512, 6) and 0 < s["before_mobile"].mean() < 1
    assert abs(float(s["axis"].norm()) - 1) < 1e-5
    text = format_stats(dataset_stats(root))
    assert "affordance tries: 60" in text and "revolute |state change|" in text


def test_stored_positives_really_moved(dataset, tmp_path):
    root, seeds, _ = dataset
    z = load_shard(root, seeds[0])
    labels = z["aff_try_label"]
    assert labels.sum() > 0
    with PyBulletWorld(load_scene(write_apartment(seeds[0], tmp_path))) as world:
        gripper = FloatingBallGripper(world, PullConfig(distance_m=TINY.pull_m))
        start = world.save_state()
        for t in np.flatnonzero(labels)[:3]:
            k = int(np.flatnonzero(z["aff_try_part"][t] >= 0)[0])
            point = z["aff_xyz"][z["aff_try_index"][t]].astype(np.float64)
            # the stored scan xyz is quantised to 1 mm; the pull must reproduce the motion anyway
            normal = z["aff_try_normal"][t].astype(np.float64)
            world.restore_state(start)
            res = gripper.pull(point, normal, pull_directions(normal)[TINY.directions[k]])
            joint = world.joints[int(z["aff_try_part"][t, k])]
            moved = abs(res.truth.joint_deltas[joint.name])
            assert moved == pytest.approx(abs(float(z["aff_try_delta"][t, k])), rel=0.05, abs=0.01)
    # labels can be re-thresholded from the raw deltas without re-simulation
    prismatic = [j["joint_type"] == "prismatic" for j in json.loads(
        (root / "shards" / f"scene_{seeds[0]:07d}.json").read_text())["parts"]]
    np.testing.assert_array_equal(relabel(z["aff_try_part"], z["aff_try_delta"], prismatic, 15.0, 0.05), labels)
    assert relabel(z["aff_try_part"], z["aff_try_delta"], prismatic, 89.0, 0.9).sum() < labels.sum()


def test_resume_after_interruption_gives_the_same_manifest(dataset, tmp_path):
    root, seeds, full = dataset
    _copy_scenes(root, tmp_path, seeds[:1])  # a run killed after its first scene
    (tmp_path / "shards" / ".scene_x.npz.tmp").write_bytes(b"half-written")  # a write cut short
    resumed = collect(tmp_path, "train", seeds, TINY, workers=1, progress=False)
    assert resumed == full
    with pytest.raises(Exception, match="another split or config"):
        collect(tmp_path, "train", seeds, replace(TINY, tries=31), workers=1, progress=False)


def test_a_broken_scene_is_logged_and_skipped(dataset, tmp_path, monkeypatch):
    """A scene whose asset cannot load is recorded under failures/ and the run goes on."""
    import houseditto.assets.apartment as apartment

    root, seeds, _ = dataset
    _copy_scenes(root, tmp_path, seeds[1:])
    real = apartment.write_apartment

    def broken(seed, out_dir, n_rooms=None):
        path = real(seed, out_dir, n_rooms)
        sorted((path.parent / "assets").glob("*.urdf"))[-1].write_text("<robot")  # a truncated URDF
        return path

    monkeypatch.setattr(apartment, "write_apartment", broken)
    m = collect(tmp_path, "train", seeds, TINY, workers=1, progress=False)
    assert m["scene_seeds"]["failed"] == [seeds[0]] and m["counts"]["scenes"] == 1
    failure = json.loads((tmp_path / "failures" / f"scene_{seeds[0]:07d}.json").read_text())
    assert failure["seed"] == seeds[0] and ".urdf: not valid XML" in failure["error"]


def test_ray_executor_writes_the_same_shards(dataset, tmp_path):
    """The same command scales out: on a local Ray instance the Ray executor produces the local pool's
    manifest (the [ray] extra, part of the test extras)."""
    ray = pytest.importorskip("ray")
    root, seeds, full = dataset
    _copy_scenes(root, tmp_path, seeds[1:])
    try:
        manifest = collect(tmp_path, "train", seeds, TINY, executor="ray", progress=False)
    finally:
        ray.shutdown()
    assert manifest == full


def test_datasets_are_deterministic_and_augment_consistently(dataset):
    from houseditto.conventions import point_line_distance

    root, _, _ = dataset
    aug = ArticulationSamples(root, n_points=256, seed=3)
    plain = ArticulationSamples(root, n_points=256, augment=NO_AUGMENT, seed=3)
    a, b = aug[0], aug[0]
    torch_equal = all(bool((a[k] == b[k]).all()) for k in ("before", "axis", "pivot"))
    assert torch_equal
    aug.set_epoch(1)
    assert not bool((aug[0]["before"] == a["before"]).all())
    # rotation about z keeps gravity: z coordinates and axis z-components are unchanged
    p = plain[0]
    assert abs(float(a["axis"][2]) - float(p["axis"][2])) < 1e-6
    assert abs(float(a["axis"].norm()) - 1.0) < 1e-6
    # the contact keeps its distance to the joint axis under the augmentation
    da = point_line_distance(a["contact_before"].numpy(), a["pivot"].numpy(), a["axis"].numpy())
    dp = point_line_distance(p["contact_before"].numpy(), p["pivot"].numpy(), p["axis"].numpy())
    assert da == pytest.approx(dp, abs=1e-5)
    blocks = AffordanceBlocks(root, n_points=512, blocks_per_scene=2, seed=5)
    np.testing.assert_array_equal(blocks[1]["points"].numpy(), blocks[1]["points"].numpy())
    annotated = AffordanceBlocks(root, n_points=512, blocks_per_scene=2, seed=5, label="annotation")
    assert (annotated[1]["labels"] >= 0).all()  # annotation-style labels cover every point


def test_ray_tasks_write_through_the_driver_and_a_dead_worker_is_recorded(tmp_path):
    """Ray tasks write into their own node's scratch folder and the driver writes what they return
    (nodes share no disk); a task whose worker process dies is recorded under failures/, not fatal."""
    import os

    ray = pytest.importorskip("ray")
    from houseditto.data.collect import EXECUTORS, SceneOutcome

    def job(root, seed, cfg):  # nested: Ray ships it by value to its workers
        if seed == 2:
            os._exit(1)  # the worker process dies mid-scene
        (Path(root) / "shards").mkdir(parents=True, exist_ok=True)
        (Path(root) / "shards" / f"{seed}.txt").write_text(f"scene {seed} {cfg}")
        return SceneOutcome(seed, True, "ok")

    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False, ignore_reinit_error=True)
    try:
        outcomes = {o.seed: o for o in EXECUTORS["ray"](job, str(tmp_path), [1, 2, 3], "c", 2)}
    finally:
        ray.shutdown()
    assert outcomes[1].ok and outcomes[3].ok and not outcomes[2].ok
    assert (tmp_path / "shards" / "1.txt").read_text() == "scene 1 c"  # written by the driver
    assert sorted(p.name for p in (tmp_path / "shards").iterdir()) == ["1.txt", "3.txt"]
    failure = json.loads(next((tmp_path / "failures").glob("*.json")).read_text())
    assert failure["seed"] == 2 and failure["error"]
