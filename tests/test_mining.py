"""Hard-example mining: a model's own hotspots on stored training scans, pulled and labelled."""

from __future__ import annotations

import json

import numpy as np
import pytest

from houseditto.data.mining import MineConfig, load_mined, mine
from houseditto.data.storage import load_shard
from houseditto.errors import HousedittoError, InputFileError
from houseditto.pipeline.hotspots import NMSConfig
from houseditto.weights import packaged

WEIGHTS = packaged("affordance.pt")


@pytest.fixture(scope="module")
def mined(dataset, tmp_path_factory):
    root, seeds, _ = dataset
    out = tmp_path_factory.mktemp("mined")
    cfg = MineConfig(str(root), WEIGHTS, NMSConfig(max_hotspots=12))
    return root, seeds, out, cfg, mine(out, cfg, workers=1, progress=False)


def test_mined_labels_are_the_pull_outcomes_on_the_stored_scan(mined):
    from houseditto.assets.apartment import write_apartment
    from houseditto.assets.scene_spec import load_scene
    from houseditto.pipeline.hotspots import Hotspot
    from houseditto.sim.judge import judge_hotspots
    from houseditto.sim.world import PyBulletWorld

    root, seeds, out, _, totals = mined
    assert totals["scenes"] == len(seeds) and totals["failed"] == 0
    assert totals["hotspots"] == 12 * len(seeds) and 0 < totals["positives"] < totals["hotspots"]
    for seed in seeds:
        z = load_shard(root, seed)
        m = np.load(out / "shards" / f"scene_{seed:07d}.npz")
        idx, lab = m["try_index"], m["try_label"]
        assert set(np.unique(lab)) <= {0, 1} and idx.max() < len(z["aff_xyz"])
        assert np.all(np.diff(-m["try_score"]) >= 0)  # NMS order: best first
        assert np.all(z["aff_part_index"][idx[lab == 1]] >= 0)  # only a part's surface can open it
        # the benchmark's judge, in a fresh copy of the scene, agrees with the stored labels
        with PyBulletWorld(load_scene(write_apartment(seed, out / f"scene_{seed}"))) as world:
            hs = [Hotspot(z["aff_xyz"][i].astype(np.float64), n.astype(np.float64), 1.0, int(i))
                  for i, n in zip(idx, m["try_normal"])]
            judged = np.array([o.success for o in judge_hotspots(world, hs)])
        assert np.mean(judged == (lab == 1)) >= 0.9


def test_mining_resumes_and_refuses_another_config(mined):
    root, seeds, out, cfg, totals = mined
    shard = out / "shards" / f"scene_{seeds[0]:07d}.npz"
    stamp = shard.stat().st_mtime_ns
    assert mine(out, cfg, workers=1, progress=False) == totals
    assert shard.stat().st_mtime_ns == stamp  # finished scenes are not redone
    with pytest.raises(HousedittoError, match="another dataset, model or NMS"):
        mine(out, MineConfig(str(root), WEIGHTS, NMSConfig(max_hotspots=5)), workers=1, progress=False)
    assert json.loads((out / "config.json").read_text())["nms"]["max_hotspots"] == 12
    with pytest.raises(InputFileError, match="weights file not found"):
        mine(out.parent / "other", MineConfig(str(root), str(out / "missing.pt")), workers=1, progress=False)


def test_mined_tries_join_the_training_blocks(mined):
    from houseditto.data.datasets import AffordanceBlocks

    root, seeds, out, _, _ = mined
    plain, joined = AffordanceBlocks(root), AffordanceBlocks(root, mined=[out])
    for k, seed in enumerate(seeds):
        idx, lab = load_mined([out], seed)
        assert len(idx) == 12
        assert np.array_equal(joined.scenes[k]["labels"][idx], lab)
        assert set(np.flatnonzero(plain.scenes[k]["labels"] >= 0)) | set(idx) == \
            set(np.flatnonzero(joined.scenes[k]["labels"] >= 0))
        assert np.array_equal(plain.scenes[k]["centres"], joined.scenes[k]["centres"])
