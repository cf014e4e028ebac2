"""Affordance pieces: metrics, loss, point NMS, block tiling, checksummed weights, the hotspots verb."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch

from houseditto.errors import InputFileError
from houseditto.models.affordance import AffordanceNet, AffordanceNetConfig, bce_dice_loss
from houseditto.pipeline.affordance_map import BlockConfig, block_centres, predict_affordance
from houseditto.pipeline.hotspots import NMSConfig, point_nms
from houseditto.scan_io import load_scan, read_ply, write_ply
from houseditto.train.affordance import average_precision, f1_at
from houseditto.types import PointCloud
from houseditto.weights import load_checked, save_checkpoint, write_sha256sums

TINY_NET = AffordanceNetConfig(levels=((64, (0.1,), (8,), ((16, 16),)), (16, (0.4,), (8,), ((32, 32),))),
                               fp_widths=((32,), (16,)), head_width=16)


def test_average_precision_and_f1_by_hand():
    scores = np.array([0.9, 0.8, 0.7, 0.6, 0.2])
    labels = np.array([1, 0, 1, 0, 1])
    # precision at the positives: 1/1, 2/3, 3/5 → mean
    assert average_precision(scores, labels) == pytest.approx((1 + 2 / 3 + 3 / 5) / 3)
    # at 0.5: predicted 4, true positives 2, actual positives 3 → 2·2 / (4 + 3)
    assert f1_at(scores, labels, 0.5) == pytest.approx(4 / 7)


def test_loss_ignores_untried_points():
    logits = torch.tensor([[5.0, -5.0, 100.0, -100.0]])
    labels = torch.tensor([[1, 0, -1, -1]])
    flipped = torch.tensor([[5.0, -5.0, -100.0, 100.0]])
    assert float(bce_dice_loss(logits, labels)) == pytest.approx(float(bce_dice_loss(flipped, labels)))
    assert float(bce_dice_loss(logits, labels)) < 0.02
    assert float(bce_dice_loss(-logits, labels)) > 1.0


def test_point_nms_keeps_local_maxima_above_threshold():
    xyz = np.array([[0, 0, 0], [0.05, 0, 0], [1, 0, 0], [1.1, 0, 0], [3, 0, 0]], float)
    scores = np.array([0.9, 0.95, 0.6, 0.7, 0.4])
    keep = point_nms(xyz, scores, NMSConfig(min_score=0.5, radius_m=0.15))
    assert keep.tolist() == [1, 3]  # best first; neighbours suppressed; 0.4 below threshold


def test_blocks_cover_every_point():
    rng = np.random.default_rng(0)
    xy = rng.uniform([0, 0], [7.3, 4.1], (5000, 2))
    cfg = BlockConfig().for_model(None)  # the untrained net's inputs: 1.5 m blocks
    c = block_centres(xy, cfg)
    covered = np.zeros(len(xy), bool)
    for centre in c:
        covered |= np.all(np.abs(xy - centre) <= cfg.block_m / 2, axis=1)
    assert covered.all()
    assert np.max(np.diff(np.unique(c[:, 0]))) <= cfg.stride_m + 1e-9


def test_predict_affordance_scores_every_point():
    torch.manual_seed(0)
    model = AffordanceNet(TINY_NET).eval()
    rng = np.random.default_rng(1)
    cloud = PointCloud(rng.uniform([0, 0, 0], [3, 2, 2], (4000, 3)), rng.uniform(0, 1, (4000, 3)))
    p = predict_affordance(model, cloud, BlockConfig(n_points=256))
    assert p.shape == (4000,) and np.all((p > 0) & (p < 1))
    for batch in (1, 3, 16):  # the batch size changes the time only: every score to the bit
        np.testing.assert_array_equal(predict_affordance(model, cloud, BlockConfig(n_points=256, batch_size=batch)), p)


def test_shipped_weights_refuse_a_checksum_mismatch(tmp_path):
    model = AffordanceNet(TINY_NET)
    save_checkpoint(tmp_path / "affordance.pt", {"model": model.state_dict(), "config": {}})
    write_sha256sums(tmp_path)
    assert "model" in load_checked(tmp_path / "affordance.pt")
    data = bytearray((tmp_path / "affordance.pt").read_bytes())
    data[-10] ^= 0xFF
    (tmp_path / "affordance.pt").write_bytes(bytes(data))
    with pytest.raises(InputFileError, match="checksum mismatch"):
        load_checked(tmp_path / "affordance.pt")
    with pytest.raises(InputFileError, match="checksum mismatch"):  # every loader checks beside a SHA256SUMS
        AffordanceNet.from_checkpoint(tmp_path / "affordance.pt")


def test_checkpoints_build_their_net_with_the_stored_inputs(tmp_path):
    """A run's checkpoint (no SHA256SUMS beside it) loads; its stored block, points and voxel reach the map."""
    from houseditto.pipeline.affordance_map import BlockConfig

    model = AffordanceNet(TINY_NET)
    config = {"net": json.loads(json.dumps(TINY_NET.to_dict())), "n_points": 256, "block_m": 1.0, "voxel_m": 0.04}
    save_checkpoint(tmp_path / "best.pt", {"model": model.state_dict(), "config": config, "kind": "affordance"})
    back = AffordanceNet.from_checkpoint(tmp_path / "best.pt")
    resolved = BlockConfig().for_model(back)
    assert (resolved.n_points, resolved.block_m, resolved.voxel_m) == (256, 1.0, 0.04)
    assert BlockConfig(n_points=64).for_model(back).n_points == 64  # an explicit setting wins
    with pytest.raises(InputFileError, match="holds a model of kind 'affordance', expected 'verifier'"):
        from houseditto.models.verifier import HotspotVerifier

        HotspotVerifier.from_checkpoint(tmp_path / "best.pt")


def test_ply_round_trip_and_y_up(tmp_path):
    xyz = np.array([[0.0, 1.0, 2.0], [3.0, 4.0, 5.0]])
    rgb = np.array([[1.0, 0.0, 0.0], [0.0, 0.5, 1.0]])
    write_ply(tmp_path / "s.ply", xyz, rgb)
    back, col = read_ply(tmp_path / "s.ply")
    np.testing.assert_allclose(back, xyz, atol=1e-6)
    np.testing.assert_allclose(col, rgb, atol=1 / 255)
    (tmp_path / "a.ply").write_text("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n"
                                    "property float y\nproperty float z\nend_header\n1 2 3\n")
    scan = load_scan(tmp_path / "a.ply", up="y")
    np.testing.assert_allclose(scan.xyz, [[1, -3, 2]])
    (tmp_path / "bad.ply").write_text("hello")
    with pytest.raises(InputFileError, match="not a PLY"):
        load_scan(tmp_path / "bad.ply")


def test_hotspots_verb_on_a_real_scan(tmp_path, object_scene_factory):
    from houseditto.cli import main

    scene = object_scene_factory("drawer_chest", 2)
    scan = tmp_path / "scan.npz"
    assert main(["--quiet", "scan", str(scene), "--out", str(scan), "--width", "160", "--height", "120"]) == 0
    torch.manual_seed(0)
    model = AffordanceNet(TINY_NET)
    save_checkpoint(tmp_path / "w" / "affordance.pt", {"model": model.state_dict(), "config": {"net": json.loads(
        json.dumps(TINY_NET.to_dict()))}})
    write_sha256sums(tmp_path / "w")
    out = tmp_path / "hotspots.json"
    weights = str(tmp_path / "w" / "affordance.pt")
    assert main(["--quiet", "hotspots", str(scan), "--out", str(out), "--weights", weights, "--verifier", "",
                 "--min-score", "0.0", "--radius", "0.3"]) == 0
    doc = json.loads(out.read_text())
    assert doc["format_version"] == 1 and len(doc["hotspots"]) > 3 and doc["score"] == "affordance"
    pts = np.array([h["point"] for h in doc["hotspots"]])
    assert np.all(np.linalg.norm(pts[:, None] - pts[None], axis=-1)[np.triu_indices(len(pts), 1)] > 0.3)
    assert (tmp_path / "hotspots.html").exists()
    # with the shipped verifier's second look: a subset of the same candidates, by the verifier's score
    assert main(["--quiet", "hotspots", str(scan), "--out", str(tmp_path / "v.json"), "--weights", weights,
                 "--min-score", "0.0", "--radius", "0.3"]) == 0
    verified = json.loads((tmp_path / "v.json").read_text())
    assert verified["score"] == "verifier" and verified["verifier"] == "verifier.pt"
    assert {h["index"] for h in verified["hotspots"]} <= {h["index"] for h in doc["hotspots"]}
    assert all(h["score"] >= 0.5 for h in verified["hotspots"])
