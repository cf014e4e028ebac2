"""The stage timer: nested stages told apart, every binding of a function timed, all restored after."""

from __future__ import annotations

import numpy as np

from houseditto.sim import camera, sensing
from houseditto.speed import StageTimer, markdown
from houseditto.types import PointCloud


def _clouds(n: int = 2000) -> list[PointCloud]:
    rng = np.random.default_rng(0)
    return [PointCloud(rng.uniform(0, 1, (n, 3)), rng.uniform(0, 1, (n, 3))) for _ in range(2)]


def test_stage_timer_nests_counts_and_restores():
    stages = (("fusion", "houseditto.sim.camera:fuse"), ("downsample", "houseditto.sim.camera:voxel_downsample"))
    original_fuse, original_sensing_fuse = camera.fuse, sensing.fuse
    with StageTimer(stages) as timer:
        assert sensing.fuse is not original_sensing_fuse  # the `from ... import fuse` binding is wrapped too
        fused = sensing.fuse(_clouds(), 0.05)
        camera.voxel_downsample(fused, 0.1)
    assert camera.fuse is original_fuse and sensing.fuse is original_sensing_fuse
    totals = dict(timer.totals)
    assert totals[("fusion",)][1] == 1 and totals[("fusion", "downsample")][1] == 1
    assert totals[("downsample",)][1] == 1  # called outside fusion: its own path
    assert totals[("fusion", "downsample")][0] <= totals[("fusion",)][0]
    rows = timer.rows()
    names = [r["stage"] for r in rows]
    assert sorted(names) == ["downsample", "fusion", "fusion / downsample"]
    assert names.index("fusion / downsample") == names.index("fusion") + 1  # depth first
    assert all(0 <= r["share"] for r in rows) and "| fusion |" in markdown(rows, "t")
