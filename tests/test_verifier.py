"""The hotspot verifier: crops in the hotspot frame, its data (real pulls), training and the second look."""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.spatial import cKDTree

from conftest import TINY, one_room_seeds
from houseditto.errors import HousedittoError, InputFileError
from houseditto.pipeline.hotspots import Hotspot
from houseditto.pipeline.verifier import CropConfig, ScanWindows, crop_hotspot, hotspot_frame, verifier_inputs
from houseditto.weights import packaged

WEIGHTS = packaged("affordance.pt")


def test_hotspot_frame_faces_out_of_the_surface_and_keeps_gravity():
    eyes = np.array([[0.0, 0.0, 1.5]])
    rot = hotspot_frame(np.zeros(3), np.array([0.0, 1.0, 0.1]) / np.sqrt(1.01), eyes)
    assert np.allclose(rot @ rot.T, np.eye(3), atol=1e-9) and np.isclose(np.linalg.det(rot), 1.0)
    assert np.allclose(rot[0], [0, 1, 0]) and np.allclose(rot[2], [0, 0, 1])
    # a lid faces up: x points (horizontally) to the camera that saw it
    rot = hotspot_frame(np.array([2.0, 0.0, 0.5]), np.array([0.0, 0.0, 1.0]), np.array([[2.0, -3.0, 1.5], [9, 9, 1]]))
    assert np.allclose(rot[0], [0, -1, 0])


def _wall_with_step(step_m=0.025):
    """A 2 m × 2 m wall at x = 0 facing +x; its y > 0 half 2.5 cm proud; 2.5 cm grid, rgb by half."""
    y, z = np.meshgrid(np.arange(-1, 1, 0.025), np.arange(0, 2, 0.025), indexing="ij")
    xyz = np.stack([np.where(y > 0, step_m, 0.0), y, z], -1).reshape(-1, 3)
    rgb = np.where(xyz[:, 1:2] > 0, [1.0, 0, 0], [0, 0, 1.0])
    return xyz, rgb


def test_crop_is_the_window_in_the_hotspot_frame():
    xyz, rgb = _wall_with_step()
    xyz = np.vstack([xyz, [[0.1, -0.3, 1.0], [3.0, 0.0, 1.0]]])  # one point in front, one far away
    rgb = np.vstack([rgb, [[0, 1, 0], [0, 1, 0]]])
    cfg = CropConfig(half_m=0.5, depth_m=(-0.4, 0.25))
    point, normal = np.array([0.0, -0.3, 1.0]), np.array([1.0, 0.0, 0.0])
    crop = crop_hotspot(cKDTree(xyz), xyz, rgb, point, normal, np.array([[2.0, 0, 1.5]]), cfg)
    local = crop[:, :3]
    assert np.all(np.abs(local[:, 1:]) <= 0.5 + 1e-6) and local[:, 0].min() >= -0.4
    assert np.any(np.all(np.isclose(local, [0.1, 0.0, 0.0], atol=1e-5), axis=1))  # in front: +x
    assert not np.any(np.isclose(local[:, 0], 3.0))
    proud = crop[:, 3] == 1.0  # the proud half (world y > 0): 2.5 cm in front, ≥ 0.3 m along +y (z × x)
    assert proud.any() and np.allclose(local[proud, 0], 0.025, atol=1e-6) and np.all(local[proud, 1] > 0.3 - 1e-6)
    assert np.allclose(crop[:, 6], crop[:, 2] + 1.0, atol=1e-6)  # height above the floor
    n_expected = np.sum((np.abs(xyz[:, 1] + 0.3) <= 0.5) & (np.abs(xyz[:, 2] - 1.0) <= 0.5) & (xyz[:, 0] < 1))
    assert len(crop) == n_expected


def test_verifier_inputs_fixed_size_and_normal_z():
    xyz, rgb = _wall_with_step()
    hs = [Hotspot(np.array([0.0, -0.3, 1.0]), np.array([1.0, 0.0, 0.0]), 0.9, 0),
          Hotspot(np.array([0.0, 0.5, 1.9]), np.array([0.6, 0.0, 0.8]), 0.8, 1)]
    crops, nz = verifier_inputs(ScanWindows(xyz, rgb, np.array([[2.0, 0, 1.5]]), CropConfig(n_points=256)), hs)
    assert crops.shape == (2, 256, 7) and crops.dtype == np.float32
    assert np.allclose(nz, [0.0, 0.8])


def test_verifier_features_do_not_depend_on_the_batch_size():
    from dataclasses import replace

    from houseditto.models.verifier import HotspotVerifier
    from houseditto.pipeline.verifier import VerifyConfig, verifier_features

    model = HotspotVerifier.from_checkpoint(packaged("verifier.pt"))
    xyz, rgb = _wall_with_step()
    rng = np.random.default_rng(2)
    hs = [Hotspot(np.array([0.0, y, z]), np.array([1.0, 0.0, 0.0]), 0.5, i)
          for i, (y, z) in enumerate(rng.uniform([-0.8, 0.3], [0.8, 1.9], (11, 2)))]
    windows = ScanWindows(xyz, rgb, np.array([[2.0, 0, 1.5]]), CropConfig().for_model(model))
    probs, feats = verifier_features(model, windows, hs)
    for batch in (1, 4, 32):  # the batch size changes the time only: every feature to the bit
        p, f = verifier_features(model, windows, hs, replace(VerifyConfig(), batch_size=batch))
        np.testing.assert_array_equal(f, feats)
        np.testing.assert_array_equal(p, probs)


def test_verifier_forward_shapes_and_gradients():
    import torch

    from houseditto.models.verifier import HotspotVerifier

    torch.manual_seed(0)
    model = HotspotVerifier()
    crops = torch.rand(3, 512, 7) - 0.5
    out = model(crops, torch.zeros(3))
    assert out.shape == (3,)
    out.sum().backward()
    assert all(p.grad is not None for p in model.parameters() if p.requires_grad)
    model.eval()
    with torch.no_grad():  # no batch coupling in eval mode: a crop's score does not depend on the others
        assert torch.allclose(model(crops[:1], torch.zeros(1)), model(crops, torch.zeros(3))[:1], atol=1e-5)


def test_kept_precision_counts_per_scene():
    from houseditto.train.verifier import kept_precision

    prob = np.array([0.9, 0.2, 0.8, 0.6, 0.1, 0.7])
    label = np.array([1, 0, 1, 0, 0, 1])
    scene = np.array([1, 1, 1, 2, 2, 2])
    r = kept_precision(prob, label, scene, max_hotspots=2)
    # scene 1: affordance keeps rows 0, 1 (1 of 2); verifier keeps 0, 2 (2 of 2)
    # scene 2: affordance keeps 3, 4 (0 of 2); verifier keeps 5, 3 (1 of 2)
    assert r["affordance_hotspots"] == 4 and r["affordance_successes"] == 1
    assert r["verified_hotspots"] == 4 and r["verified_successes"] == 3
    assert r["verified_precision"] == pytest.approx(0.75)


@pytest.fixture(scope="module")
def verifier_data(tmp_path_factory):
    """Verifier data of one real one-room apartment: 12 hotspots pulled."""
    from houseditto.data.verifier_data import VerifierDataConfig, collect_verifier_data

    seeds = one_room_seeds(1)
    out = tmp_path_factory.mktemp("verifier_data")
    cfg = VerifierDataConfig(WEIGHTS, candidates=12, store_points=512, scan=TINY.scan)
    return out, seeds, cfg, collect_verifier_data(out, "train", seeds, cfg, workers=1, progress=False)


def test_verifier_data_labels_are_the_benchmark_judge(verifier_data):
    from houseditto.assets.apartment import write_apartment
    from houseditto.assets.scene_spec import load_scene
    from houseditto.data.verifier_data import load_verifier_data
    from houseditto.sim.judge import judge_hotspots
    from houseditto.sim.world import PyBulletWorld

    out, seeds, _, totals = verifier_data
    assert totals == {"scenes": 1, "hotspots": 12, "positives": totals["positives"], "failed": 0}
    assert 0 < totals["positives"] < 12
    d = load_verifier_data(out)
    assert d["crops"].shape == (12, 512, 7) and np.all(d["n_points"] > 50) and np.all(d["n_points"] <= 512)
    assert np.all(np.diff(-d["score"]) >= 0) and np.all(d["scene"] == seeds[0])
    z = np.load(out / "shards" / f"scene_{seeds[0]:07d}.npz")
    for k in range(12):  # each crop is centred on its hotspot, and its height channel is the world z
        c = d["crops"][k, :d["n_points"][k]].astype(np.float32)
        assert np.linalg.norm(c[:, :3], axis=1).min() < 0.08  # a thinned window: its centre still populated
        assert np.allclose(c[:, 6] - c[:, 2], z["point"][k, 2], atol=0.01)
    # the label is the judge's verdict on the stored hotspot, in a fresh copy of the scene
    from houseditto.geometry import estimate_normals
    from houseditto.sim.sensing import scan_scene

    with PyBulletWorld(load_scene(write_apartment(seeds[0], out / "fresh"))) as world:
        scan = scan_scene(world, TINY.scan, seed=seeds[0])
        idx = cKDTree(scan.xyz).query(z["point"])[1]
        normals = estimate_normals(scan.xyz, np.asarray(scan.meta["viewpoints"]), at=idx)
        hs = [Hotspot(scan.xyz[i].astype(np.float64), n, 1.0, int(i)) for i, n in zip(idx, normals)]
        judged = np.array([o.success for o in judge_hotspots(world, hs)])
    assert np.array_equal(judged, z["label"] == 1)


def test_verifier_data_resumes_and_refuses_another_config(verifier_data, tmp_path):
    from houseditto.data.verifier_data import VerifierDataConfig, collect_verifier_data, load_verifier_data

    out, seeds, cfg, totals = verifier_data
    shard = out / "shards" / f"scene_{seeds[0]:07d}.npz"
    stamp = shard.stat().st_mtime_ns
    assert collect_verifier_data(out, "train", seeds, cfg, workers=1, progress=False) == totals
    assert shard.stat().st_mtime_ns == stamp
    with pytest.raises(HousedittoError, match="another split, model or config"):
        collect_verifier_data(out, "train", seeds, VerifierDataConfig(WEIGHTS, candidates=5), workers=1,
                              progress=False)
    assert json.loads((out / "config.json").read_text())["candidates"] == 12
    with pytest.raises(InputFileError, match="no finished scenes"):
        load_verifier_data(tmp_path)


def test_verifier_trains_resumes_and_verifies(verifier_data, tmp_path):
    from houseditto.data.verifier_data import VerifierCrops
    from houseditto.models.verifier import HotspotVerifier
    from houseditto.pipeline.verifier import verified_hotspots, verify_scores
    from houseditto.train.checkpoint import ship_checkpoint
    from houseditto.train.verifier import VerifierTrainConfig, train_verifier

    out = verifier_data[0]
    ds = VerifierCrops(out, n_points=256, augment=True, seed=3)
    a, b = ds[0], ds[0]
    assert a["crop"].shape == (256, 7) and np.array_equal(a["crop"].numpy(), b["crop"].numpy())
    ds.set_epoch(1)
    assert not np.array_equal(a["crop"].numpy(), ds[0]["crop"].numpy())
    cfg = VerifierTrainConfig(data=(str(out),), val=(str(out),), out=str(tmp_path / "run"), epochs=1,
                              batch_size=4, n_points=256, max_hotspots=8)
    h = train_verifier(cfg, progress=False)
    assert len(h) == 1 and 0.0 <= h[0]["val_ap"] <= 1.0 and h[0]["affordance_hotspots"] == 8
    written = (tmp_path / "run" / "last.pt").stat().st_mtime_ns
    again = train_verifier(cfg, progress=False)  # finished: a rerun resumes and trains nothing
    assert len(again) == 1 and (tmp_path / "run" / "last.pt").stat().st_mtime_ns == written
    ship_checkpoint(tmp_path / "run" / "best.pt", tmp_path / "verifier.pt")
    model = HotspotVerifier.from_checkpoint(tmp_path / "verifier.pt")
    xyz, rgb = _wall_with_step()
    cands = [Hotspot(np.array([0.0, y, 1.0]), np.array([1.0, 0.0, 0.0]), 0.9 - 0.1 * k, k)
             for k, y in enumerate((-0.6, -0.2, 0.2, 0.6))]
    eyes = np.array([[2.0, 0, 1.5]])
    kept = verified_hotspots(model, xyz, rgb, cands, eyes, max_hotspots=3)
    scores = verify_scores(model, xyz, rgb, cands, eyes)
    want = [int(k) for k in np.argsort(-scores, kind="stable") if scores[k] >= 0.5][:3]
    assert [h.index for h in kept] == want  # the candidates scoring ≥ 0.5, best first, at most 3
    assert [h.score for h in kept] == pytest.approx(scores[want].tolist())


def test_tile_candidates_are_the_coverage_phases_grasps_on_the_full_scan(tmp_path):
    """``tile_candidates``: grasps of the coverage phase's tiles, each indexed onto its nearest point of
    the full scan, on static furniture as well as on parts (the loop's failed tries are mostly there)."""
    from houseditto.assets.apartment import write_apartment
    from houseditto.assets.scene_spec import load_scene
    from houseditto.data.verifier_data import tile_hotspots
    from houseditto.sim.sensing import scan_scene
    from houseditto.sim.world import PyBulletWorld

    seed = one_room_seeds(1)[0]
    with PyBulletWorld(load_scene(write_apartment(seed, tmp_path))) as world:
        scan = scan_scene(world, TINY.scan, seed=seed)
    eyes = np.asarray(scan.meta["viewpoints"])
    hotspots = tile_hotspots(scan.xyz, np.full(len(scan.xyz), 0.5), eyes, 40, np.random.default_rng(0))
    assert len(hotspots) == 40 and len({h.index for h in hotspots}) > 30
    gaps = [np.linalg.norm(scan.xyz[h.index] - h.point) for h in hotspots]
    assert max(gaps) < 0.03
    on_part = scan.truth.part_index[[h.index for h in hotspots]] >= 0
    assert 0 < on_part.sum() < len(hotspots)
    assert tile_hotspots(scan.xyz, np.zeros(len(scan.xyz)), eyes, 0, np.random.default_rng(0)) == []
