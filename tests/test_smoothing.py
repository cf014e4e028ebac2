"""Scan smoothing: rough scans projected onto their local planes, exact ones left alone."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from houseditto.geometry import roughness
from houseditto.pipeline.smoothing import SmoothConfig, smooth_scan
from houseditto.types import ScenePointCloud


def _front(rng, sigma_m: float) -> tuple[ScenePointCloud, np.ndarray]:
    """A 1 × 0.8 m cabinet front (plane x = 0) and its top (plane z = 0.8) sampled 1 cm apart, each
    point pushed off its face by Gaussian noise of ``sigma_m``; and each point's face normal."""
    y, z = np.meshgrid(np.arange(0, 1, 0.01), np.arange(0, 0.8, 0.01))
    front = np.column_stack([np.zeros(y.size), y.ravel(), z.ravel()])
    yy, xx = np.meshgrid(np.arange(0, 1, 0.01), np.arange(-0.5, 0, 0.01))
    top = np.column_stack([xx.ravel(), yy.ravel(), np.full(yy.size, 0.8)])
    normal = np.concatenate([np.tile([1.0, 0, 0], (len(front), 1)), np.tile([0, 0, 1.0], (len(top), 1))])
    xyz = np.concatenate([front, top]) + normal * rng.normal(0, sigma_m, (len(normal), 1))
    return ScenePointCloud(xyz, np.full(xyz.shape, 0.5), None, {"viewpoints": [[1.5, 0.5, 1.2]]}), normal


def _off_face_m(xyz: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """Each point's distance to its true face (x = 0 or z = 0.8)."""
    return np.where(normal[:, 0] > 0, np.abs(xyz[:, 0]), np.abs(xyz[:, 2] - 0.8))


def test_an_exact_scan_is_left_as_it_is():
    scan, _ = _front(np.random.default_rng(0), 0.0)
    assert roughness(scan.xyz) < SmoothConfig().min_roughness_m
    assert smooth_scan(scan) is scan


def test_a_noisy_scan_is_projected_onto_its_faces():
    scan, normal = _front(np.random.default_rng(1), 0.004)
    assert roughness(scan.xyz) > SmoothConfig().min_roughness_m
    smooth = smooth_scan(scan)
    assert smooth is not scan and len(smooth) == len(scan) and smooth.meta["viewpoints"] == scan.meta["viewpoints"]
    record = smooth.meta["smoothed"]
    assert record["roughness_after_m"] < 0.35 * record["roughness_before_m"]
    before, after = _off_face_m(scan.xyz, normal), _off_face_m(smooth.xyz, normal)
    inside = (scan.xyz[:, 2] < 0.7) | (scan.xyz[:, 0] < -0.1)  # away from the edge the faces share
    assert np.mean(after[inside]) < 0.35 * np.mean(before[inside])
    assert np.median(after) < np.median(before)  # the edge rounds off a little, the faces get flatter
    np.testing.assert_array_equal(smooth.rgb, scan.rgb)


def test_smoothing_can_be_turned_off():
    scan, _ = _front(np.random.default_rng(2), 0.004)
    assert smooth_scan(scan, replace(SmoothConfig(), enabled=False)) is scan


def test_the_coverage_phase_stops_at_a_lower_score_on_a_smoothed_scan_only():
    from houseditto.pipeline.system import SystemConfig, scene_explore

    cfg = SystemConfig()
    exact, _ = _front(np.random.default_rng(3), 0.0)
    assert scene_explore(smooth_scan(exact), cfg) is cfg.explore
    rough = scene_explore(smooth_scan(_front(np.random.default_rng(4), 0.004)[0]), cfg).coverage
    assert rough.min_score == cfg.explore.coverage.min_score_rough < cfg.explore.coverage.min_score
    assert rough.stop_score(True) == rough.stop_score(False) == rough.min_score_rough
