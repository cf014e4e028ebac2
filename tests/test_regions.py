"""Static planes: a planar region where pulling moved nothing has its other candidates skipped."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from houseditto.pipeline.loop import ExploreConfig, StopReason, explore_hotspots
from houseditto.pipeline.loop.coverage import CoverageConfig, scan_regions
from houseditto.pipeline.loop.regions import RegionConfig, RegionMemory
from scripted_scene import FACING, GeometricEstimator, ScriptedRobot
from scripted_scene import scripted_hotspot as _hotspot

CFG = ExploreConfig(refine_rounds=1, spread_cell_m=0.0, defer_near_failure_m=0.0)


def _plane_x(x, y, z):
    """A 1 cm grid on the plane x = ``x`` over ``y`` × ``z`` (ranges, m)."""
    u, v = (a.ravel() for a in np.meshgrid(np.arange(*y, 0.01), np.arange(*z, 0.01)))
    return np.stack([np.full_like(u, x), u, v], 1)


@pytest.fixture(scope="module")
def regions():
    """The scripted scene's wall and door front as a scan would see them from in front (1 cm grids),
    cut into planar regions."""
    wall = _plane_x(0.0, (-0.6, 1.4), (0.0, 1.2))
    wall = wall[~((wall[:, 1] > -0.01) & (wall[:, 1] < 0.41) & (wall[:, 2] > 0.19) & (wall[:, 2] < 0.81))]
    door = _plane_x(0.02, (0.0, 0.4), (0.2, 0.8))
    return scan_regions(np.concatenate([wall, door]), np.array([[2.0, 0.4, 0.6]]), CoverageConfig())


def test_the_wall_and_the_door_front_are_regions_of_their_own(regions):
    memory = RegionMemory(regions)
    wall = {memory.region_of(_hotspot(y, z, x=0.0)) for y, z in [(-0.4, 0.6), (1.2, 0.6), (1.2, 1.0), (0.2, 1.0)]}
    door = {memory.region_of(_hotspot(y, z)) for y, z in [(0.1, 0.3), (0.3, 0.5), (0.2, 0.7)]}
    assert len(wall) == 1 and len(door) == 1 and wall != door and min(wall | door) >= 0
    # facing away from the wall, or a metre in front of it, a candidate lies on no region
    assert memory.region_of(replace(_hotspot(1.2, 0.6, x=0.0), normal=-FACING)) == -1
    assert memory.region_of(_hotspot(1.2, 0.6, x=1.0)) == -1


def test_a_failure_discounts_its_region_unless_a_pull_there_moved_a_part(regions):
    memory = RegionMemory(regions)  # a try on a part's plane fails one time in ten
    doubted, sure = _hotspot(1.2, 1.0, 0.3, x=0.0), _hotspot(1.2, 1.0, 0.9, x=0.0)
    memory.record(_hotspot(-0.4, 0.6, x=0.0), moved=False)
    assert memory.discounted(doubted, 0.3) == pytest.approx(0.03 / 0.73)  # Bayes: 0.3·0.1 / (0.3·0.1 + 0.7)
    assert memory.spent(doubted) and not memory.spent(sure)  # 0.9 → 0.47
    memory.record(_hotspot(1.2, 0.6, x=0.0), moved=False)
    assert memory.spent(sure)  # two failures: 0.9 → 0.083
    assert not memory.spent(_hotspot(0.3, 0.5, 0.3)) and memory.discounted(_hotspot(0.3, 0.5), 0.3) == 0.3
    memory.record(_hotspot(0.3, 0.5), moved=True)
    memory.record(_hotspot(0.05, 0.5), moved=False)  # beside the hinge: nothing moved, but the door did
    assert not memory.spent(_hotspot(0.2, 0.7, 0.01)) and memory.static_regions == 1
    hard = RegionMemory(regions, RegionConfig(failure_rate=0.0))  # one failure and the plane is static
    hard.record(_hotspot(-0.4, 0.6, x=0.0), moved=False)
    assert hard.spent(_hotspot(1.2, 1.0, 0.99, x=0.0))
    assert not RegionMemory(None).spent(doubted)
    off = RegionMemory(regions, RegionConfig(enabled=False))
    off.record(_hotspot(-0.4, 0.6, x=0.0), moved=False)
    assert not off.spent(doubted)


def test_a_try_speaks_only_for_the_candidates_of_its_region_that_face_its_way():
    """One region round a rounded corner (a smoothed scan's fridge: door front facing +x, side panel
    facing +y): the door's success does not spare the side, and the side's failures do not discount the door."""
    from houseditto.pipeline.hotspots import Hotspot
    from houseditto.pipeline.loop.coverage import PlanarRegions

    front = _plane_x(0.0, (0.0, 0.5), (0.2, 0.8))
    side = front[:, [1, 0, 2]] + np.array([0.0, 0.5, 0.0])  # the plane y = 0.5 over x in [0, 0.5)
    xyz = np.concatenate([front, side])
    normals = np.concatenate([np.tile(FACING, (len(front), 1)), np.tile([0.0, 1.0, 0.0], (len(side), 1))])
    memory = RegionMemory(PlanarRegions(xyz, normals, np.zeros(len(xyz), int)))

    def on_side(x, z, score=0.9):
        return Hotspot(np.array([x, 0.5, z]), np.array([0.0, 1.0, 0.0]), score, 0)

    door, panel = _hotspot(0.2, 0.5, 0.3, x=0.0), on_side(0.2, 0.5, 0.3)
    assert memory.region_of(door) == memory.region_of(panel) == 0
    memory.record(_hotspot(0.3, 0.6, x=0.0), moved=True)  # the door opened
    memory.record(on_side(0.1, 0.3), moved=False)  # the side panel did not
    assert memory.spent(panel) and not memory.spent(door) and memory.discounted(door, 0.3) == 0.3
    assert memory.static_regions == 0  # a try on the region moved a part


def test_the_loop_skips_the_rest_of_a_static_wall_and_reaches_the_door(regions):
    # no room below 0.1 m (says nothing of the wall), then three doubtful wall hotspots, the door last
    hotspots = [_hotspot(-0.4, 0.05, 0.5, x=0.0), _hotspot(-0.4, 0.6, 0.4, x=0.0), _hotspot(1.2, 0.6, 0.35, x=0.0),
                _hotspot(1.2, 1.0, 0.3, x=0.0), _hotspot(0.25, 0.5, 0.2)]
    parts, log = explore_hotspots(ScriptedRobot(), hotspots, GeometricEstimator(), CFG, regions=regions)
    assert len(parts) == 1 and log.tried == 3 and log.new_part_at == [3]
    assert log.skipped_static_region == 2 and log.static_regions == 1 and log.no_room == 1
    assert log.stop_reason == StopReason.EXHAUSTED
    off = replace(CFG, static_regions=RegionConfig(enabled=False))
    parts, log = explore_hotspots(ScriptedRobot(), hotspots, GeometricEstimator(), off, regions=regions)
    assert len(parts) == 1 and log.tried == 5 and log.skipped_static_region == 0


def test_the_coverage_phase_skips_the_tiles_of_a_static_wall(regions):
    from houseditto.pipeline.loop.coverage import Tile

    def tile(h):
        return Tile((h,), h.point, h.score, calibrated=True)

    tiles = [tile(_hotspot(y, z, 0.5, x=0.0)) for y, z in [(-0.4, 0.6), (1.2, 0.6), (1.2, 1.0)]]
    tiles.append(tile(_hotspot(0.3, 0.5, 0.4)))
    # after the first wall tile failed, the other two (0.5 → 0.1) sink below the door tile and are skipped
    parts, log = explore_hotspots(ScriptedRobot(), [], GeometricEstimator(), CFG, tiles=tiles, regions=regions)
    assert len(parts) == 1 and log.coverage_tried == 2 and log.coverage_new_part_at == [2]
    assert log.skipped_static_region == 2 and log.stop_reason == StopReason.COVERED


def test_the_scene_regions_are_computed_for_the_memory_when_the_coverage_phase_is_off():
    from types import SimpleNamespace

    from houseditto.pipeline.system import SystemConfig, scene_regions

    plane = _plane_x(0.0, (0.0, 1.0), (0.0, 1.0))
    scan = SimpleNamespace(xyz=plane, meta={"viewpoints": [[2.0, 0.5, 0.5]]})
    base = SystemConfig()
    no_coverage = replace(base, explore=replace(base.explore, coverage=replace(base.explore.coverage, enabled=False)))
    regions = scene_regions(scan, no_coverage)
    assert regions is not None and len(np.unique(regions.labels[regions.sizes[regions.labels] >= 12])) == 1
    neither = replace(no_coverage, explore=replace(no_coverage.explore, static_regions=RegionConfig(enabled=False)))
    assert scene_regions(scan, neither) is None
