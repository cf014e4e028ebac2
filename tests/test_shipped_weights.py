"""The shipped weights, for real: they ship inside the package, load against their checksums and
their stored kind, and the affordance model's hotspots on a small scan land on parts that open."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from houseditto.assets.scene_spec import load_scene
from houseditto.errors import InputFileError
from houseditto.models.affordance import AffordanceNet
from houseditto.models.articulation import ArticulationNet
from houseditto.models.verifier import HotspotVerifier
from houseditto.pipeline.affordance_map import predict_affordance
from houseditto.pipeline.hotspots import NMSConfig, find_hotspots
from houseditto.sim.judge import judge_hotspots, precision
from houseditto.sim.sensing import TRAINING_SCAN, ScanConfig, scan_scene
from houseditto.sim.world import PyBulletWorld
from houseditto.weights import PACKAGED_WEIGHTS, load_model

WEIGHTS = PACKAGED_WEIGHTS
load_affordance_model = AffordanceNet.from_checkpoint


def test_weights_ship_inside_the_package_and_the_repo_path_still_works():
    repo_weights = Path(__file__).resolve().parents[1] / "weights"
    assert WEIGHTS.parent.name == "houseditto" and (WEIGHTS / "SHA256SUMS").is_file()
    assert repo_weights.resolve() == WEIGHTS.resolve()  # the documented weights/... paths
    assert (repo_weights / "affordance.pt").read_bytes() == (WEIGHTS / "affordance.pt").read_bytes()


def test_loading_the_wrong_kind_is_refused_in_one_line():
    with pytest.raises(InputFileError, match="holds a model of kind 'verifier', expected 'affordance'") as err:
        AffordanceNet.from_checkpoint(WEIGHTS / "verifier.pt")
    assert str(WEIGHTS / "verifier.pt") in str(err.value) and "\n" not in str(err.value)
    with pytest.raises(InputFileError, match="expected 'articulation'"):
        ArticulationNet.from_checkpoint(WEIGHTS / "affordance.pt")
    assert load_model(WEIGHTS / "verifier.pt", "verifier").kind == "verifier"


def test_runtime_inputs_are_read_from_the_checkpoints():
    aff = load_affordance_model(WEIGHTS / "affordance.pt")
    ver = HotspotVerifier.from_checkpoint(WEIGHTS / "verifier.pt")
    assert (aff.inputs.n_points, aff.inputs.block_m, aff.inputs.voxel_m) == (2048, 1.5, TRAINING_SCAN.voxel_m)
    assert (ver.inputs.n_points, ver.inputs.voxel_m) == (1024, TRAINING_SCAN.voxel_m)
    assert ArticulationNet.from_checkpoint(WEIGHTS / "articulation_full.pt").inputs.n_points == 1024


def test_weights_without_a_checksum_file_load_with_a_warning(tmp_path, caplog):
    import shutil

    shutil.copy(WEIGHTS / "verifier.pt", tmp_path / "mine.pt")
    with caplog.at_level("WARNING", logger="houseditto"):
        assert load_model(tmp_path / "mine.pt", "verifier").kind == "verifier"
    assert "no SHA256SUMS beside it; loaded without a checksum check" in caplog.text
    (tmp_path / "SHA256SUMS").write_text("0" * 64 + "  other.pt\n")
    with pytest.raises(InputFileError, match=r"no checksum for mine\.pt"):
        load_model(tmp_path / "mine.pt", "verifier")


@pytest.mark.parametrize("name", ["affordance.pt", "affordance_static.pt", "affordance_annotation.pt",
                                  "affordance_apartments.pt"])
def test_shipped_affordance_weights_load_with_checksums(name):
    model = load_affordance_model(WEIGHTS / name)
    assert sum(p.numel() for p in model.parameters()) > 500_000


@pytest.mark.parametrize("variant", ["full", "no-heatmap", "screwnet"])
def test_shipped_articulation_weights_load_with_checksums(variant):
    model = ArticulationNet.from_checkpoint(WEIGHTS / f"articulation_{variant}.pt")
    assert model.cfg.variant == variant and sum(p.numel() for p in model.parameters()) > 1_000_000


@pytest.mark.parametrize("name", ["verifier.pt", "verifier_last.pt", "verifier_apartments.pt", "verifier_normals.pt",
                                  "verifier_tiles.pt"])
def test_shipped_verifier_weights_load_with_checksums(name):
    model = HotspotVerifier.from_checkpoint(WEIGHTS / name)
    assert sum(p.numel() for p in model.parameters()) > 300_000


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


def test_shipped_verifier_keeps_the_hotspots_that_open_parts(one_room_apartment):
    """The second look on a room never seen in training: higher precision than the map alone, most parts kept."""
    from houseditto.pipeline.verifier import find_verified_hotspots
    affordance = load_affordance_model(WEIGHTS / "affordance.pt")
    verifier = HotspotVerifier.from_checkpoint(WEIGHTS / "verifier.pt")
    with PyBulletWorld(load_scene(one_room_apartment)) as world:
        scan = scan_scene(world, TRAINING_SCAN)
        eyes = np.asarray(scan.meta["viewpoints"])
        scores = predict_affordance(affordance, scan)
        plain = find_hotspots(scan.xyz, scores, eyes)
        kept = find_verified_hotspots(verifier, scan.xyz, scan.rgb, scores, eyes, NMSConfig())
        p_plain, o_kept = precision(judge_hotspots(world, plain)), judge_hotspots(world, kept)
        assert len(kept) >= 5 and precision(o_kept) >= p_plain + 0.1  # measured 0.81 (153) vs 0.57 (200)
        assert len({o.moved_part for o in o_kept if o.success}) >= 0.7 * len(world.joints)  # measured 16/19
