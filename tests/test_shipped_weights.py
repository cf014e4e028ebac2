"""The shipped weights, for real: they load against their checksums, and the affordance model's
hotspots on a small scan land on parts that open."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from houseditto.assets.scene_spec import load_scene
from houseditto.eval.hotspot_precision import judge_hotspots, precision
from houseditto.pipeline.affordance_map import predict_affordance
from houseditto.pipeline.hotspots import find_hotspots
from houseditto.sim.sensing import ScanConfig, scan_scene
from houseditto.sim.world import PyBulletWorld
from houseditto.train.affordance import load_affordance_model

WEIGHTS = Path(__file__).resolve().parents[1] / "weights"


@pytest.mark.parametrize("name", ["affordance.pt", "affordance_static.pt", "affordance_annotation.pt"])
def test_shipped_affordance_weights_load_with_checksums(name):
    model = load_affordance_model(WEIGHTS / name)
    assert sum(p.numel() for p in model.parameters()) > 500_000


@pytest.mark.parametrize("variant", ["full", "no-heatmap", "screwnet"])
def test_shipped_articulation_weights_load_with_checksums(variant):
    from houseditto.train.articulation import load_articulation_model

    model = load_articulation_model(WEIGHTS / f"articulation_{variant}.pt")
    assert model.cfg.variant == variant and sum(p.numel() for p in model.parameters()) > 1_000_000


def test_self_supervised_hotspots_open_parts_of_a_room(one_room_apartment):
    model = load_affordance_model(WEIGHTS / "affordance.pt")
    with PyBulletWorld(load_scene(one_room_apartment)) as world:
        scan = scan_scene(world, ScanConfig(width=320, height=240))
        scores = predict_affordance(model, scan)
        movable = scan.truth.part_index >= 0
        assert scores[movable].mean() > scores[~movable].mean() + 0.2  # the map lights up openable parts
        hotspots = find_hotspots(scan.xyz, scores, np.asarray(scan.meta["viewpoints"]))
        outcomes = judge_hotspots(world, hotspots)
        assert len(hotspots) >= 5
        assert precision(outcomes) >= 0.55  # measured 0.64 (val apartments: 0.65)
        assert len({o.moved_part for o in outcomes if o.success}) >= 0.6 * len(world.joints)  # measured 15/19
