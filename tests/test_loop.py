"""The interaction loop's parts on the scripted robot of :mod:`scripted_scene` (no simulator)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from houseditto.conventions import axis_angle_error
from houseditto.pipeline.hotspots import Hotspot
from houseditto.pipeline.loop import ExploreConfig, PartBook, StopReason, TrialStatus, explore_hotspots, try_hotspot
from houseditto.pipeline.loop.queue import HotspotQueue
from scripted_scene import FACING, HINGE, GeometricEstimator, ScriptedRobot
from scripted_scene import scripted_hotspot as _hotspot

CFG = ExploreConfig(refine_rounds=2)


def test_a_pull_on_the_door_moves_it_and_one_on_the_wall_does_not():
    robot = ScriptedRobot()
    moved = try_hotspot(robot, _hotspot(0.3, 0.5), CFG)
    assert moved.status == TrialStatus.MOVED and moved.interaction is not None
    assert moved.pulls == 1 and np.allclose(moved.direction, FACING) and robot.angle > np.deg2rad(30)
    robot.reset()
    wall = try_hotspot(robot, _hotspot(1.0, 0.5, x=0.0), CFG)
    assert wall.status == TrialStatus.NOTHING_MOVED and wall.pulls == len(CFG.directions) and robot.angle == 0
    low = try_hotspot(robot, _hotspot(0.3, 0.05, x=0.0), CFG)
    assert low.status == TrialStatus.NO_ROOM and low.pulls == 1


def test_a_hotspot_the_scan_put_off_the_door_is_settled_on_the_close_look_and_opens_it():
    # 5 cm in front of the door, its normal 11° off: the gripper would find nothing to grasp there
    off = Hotspot(np.array([0.07, 0.3, 0.5]), np.array([1.0, 0.2, 0.0]) / np.hypot(1.0, 0.2), 0.9, 0)
    cfg = replace(CFG, settle_min_points=2)  # the scripted door is a 2 cm grid (a real close look: 1 cm voxels)
    robot = ScriptedRobot()
    moved = try_hotspot(robot, off, cfg)
    assert moved.status == TrialStatus.MOVED and robot.angle > np.deg2rad(30)
    assert abs(moved.hotspot.point[0] - 0.02) < 0.005  # on the door's front (x = 0.02)
    assert np.degrees(np.arccos(min(1.0, moved.hotspot.normal @ FACING))) < 1.0
    robot.reset()
    unsettled = try_hotspot(robot, off, replace(cfg, settle_on_m=np.inf))
    assert unsettled.status == TrialStatus.NOTHING_MOVED and robot.angle == 0
    on_it = _hotspot(0.3, 0.5)  # already on the seen door: pulled where it is
    assert try_hotspot(robot, on_it, cfg).hotspot is on_it


def test_the_loop_finds_the_door_refines_its_axis_and_skips_the_rest_of_it():
    robot = ScriptedRobot()
    hotspots = [_hotspot(0.3, 0.5), _hotspot(0.2, 0.3, 0.8), _hotspot(1.0, 0.6, 0.7, x=0.0),
                _hotspot(1.1, 0.6, 0.6, x=0.0)]
    parts, log = explore_hotspots(robot, hotspots, GeometricEstimator(), replace(CFG, spread_cell_m=0.0))
    assert len(parts) == 1 and log.new_part_at == [1]
    door = parts[0]
    assert door.joint_type == "revolute" and door.rounds >= 2
    assert np.rad2deg(axis_angle_error(door.axis, [0, 0, 1])) < 0.5
    assert np.linalg.norm(np.cross(door.pivot - HINGE, [0, 0, 1])) < 0.01  # the hinge line, within 1 cm
    assert door.range[1] > np.deg2rad(45)  # the rounds' openings add up along the final axis
    # the second door hotspot lies on the found part; of the two wall hotspots the second is deferred
    # next to the first's failure and then tried last
    assert log.skipped_on_part == 1 and log.deferred == 1 and log.tried == 3 and log.deferred_tried_at == [3]
    assert log.succeeded == 1 and log.stop_reason == StopReason.EXHAUSTED
    assert robot.angle == 0.0  # reset after every hotspot
    _, log = explore_hotspots(robot, hotspots, GeometricEstimator(),
                              replace(CFG, spread_cell_m=0.0, max_deferred_tries=0))
    assert log.tried == 2 and log.deferred_tried_at == [] and log.stop_reason == StopReason.DEFERRED


def test_patience_and_budget_stop_the_loop_and_say_why():
    wall = [_hotspot(-0.5 + 0.3 * k, 1.0, 1.0 - 0.01 * k, x=0.0) for k in range(6)]
    _, log = explore_hotspots(ScriptedRobot(), wall, GeometricEstimator(),
                              replace(CFG, patience=3, defer_near_failure_m=0.0, spread_cell_m=0.0))
    assert log.tried == 3 and log.stop_reason == StopReason.PATIENCE
    _, log = explore_hotspots(ScriptedRobot(), wall, GeometricEstimator(),
                              replace(CFG, max_hotspots_tried=2, patience=0, defer_near_failure_m=0.0))
    assert log.tried == 2 and log.stop_reason == StopReason.BUDGET


def test_the_queue_defers_hotspots_facing_the_same_way_near_a_failure():
    near, far, turned = _hotspot(1.1, 0.6, 0.8), _hotspot(-0.5, 0.6, 0.7), _hotspot(1.15, 0.6, 0.6)
    turned = replace(turned, normal=np.array([0.0, 1.0, 0.0]))
    queue = HotspotQueue([_hotspot(1.0, 0.6), near, far, turned], replace(CFG, spread_cell_m=0.0))
    first = queue.pop()
    queue.failed(first)
    assert [queue.pop() for _ in range(3)] == [far, turned, near]
    assert queue.pop() is None and queue.deferred == 1


def test_a_second_look_at_a_found_part_merges_into_it():
    robot = ScriptedRobot()
    cfg = replace(CFG, refine_rounds=0)
    book, rounds = PartBook(cfg), 0
    for y in (0.3, 0.2):
        parts, _ = explore_hotspots(robot, [_hotspot(y, 0.5)], GeometricEstimator(), cfg)
        assert len(parts) == 1
        rounds += parts[0].rounds
        assert book.add(parts[0]) == (y == 0.3)
    assert len(book.parts) == 1 and len(book.parts[0].interactions) == rounds
    assert book.covers(np.array([0.02, 0.2, 0.4])) and not book.covers(np.array([0.0, 1.0, 0.4]))


def test_sideways_pulls_do_not_open_a_closed_door_and_the_next_direction_is_tried():
    sideways = try_hotspot(ScriptedRobot(), _hotspot(0.3, 0.5), replace(CFG, directions=("left", "right")))
    assert sideways.status == TrialStatus.NOTHING_MOVED and sideways.pulls == 2
    then_back = try_hotspot(ScriptedRobot(), _hotspot(0.3, 0.5), replace(CFG, directions=("left", "backward")))
    assert then_back.status == TrialStatus.MOVED and then_back.pulls == 2


def _tiles(score_wall: float, score_door: float, calibrated: bool = True):
    """Coverage tiles of the scripted scene: four wall tiles (nothing moves), then the door's."""
    from houseditto.pipeline.loop.coverage import Tile

    wall = [Tile((_hotspot(-0.5 + 0.3 * k, 1.0, score_wall, x=0.0),), np.array([0.0, -0.5 + 0.3 * k, 1.0]),
                 score_wall, calibrated) for k in range(4)]
    door = Tile((_hotspot(0.3, 0.5, score_door),), np.array([0.02, 0.2, 0.5]), score_door, calibrated)
    return [*wall, door]


def test_coverage_stop_rules_end_the_phase_and_say_why():
    from houseditto.pipeline.loop.coverage import CoverageConfig

    base = replace(CFG, spread_cell_m=0.0)
    cover = CoverageConfig(skip_failure_m=0.0)
    parts, log = explore_hotspots(ScriptedRobot(), [], GeometricEstimator(), replace(base, coverage=cover),
                                  tiles=_tiles(0.4, 0.3))
    assert len(parts) == 1 and log.coverage_tried == 5 and log.coverage_new_part_at == [5]
    assert log.coverage_scores == [0.4] * 4 + [0.3] and log.stop_reason == StopReason.COVERED
    _, log = explore_hotspots(ScriptedRobot(), [], GeometricEstimator(),
                              replace(base, coverage=replace(cover, patience=3)), tiles=_tiles(0.4, 0.3))
    assert log.coverage_tried == 3 and log.stop_reason == StopReason.COVERAGE_PATIENCE
    parts, log = explore_hotspots(ScriptedRobot(), [], GeometricEstimator(), replace(
        base, coverage=replace(cover, min_score=0.35, min_score_no_part=0.35)), tiles=_tiles(0.4, 0.3))
    assert not parts and log.coverage_tried == 4 and log.stop_reason == StopReason.COVERAGE_SCORE
    parts, log = explore_hotspots(ScriptedRobot(), [], GeometricEstimator(),  # nothing found yet: the lower bar
                                  replace(base, coverage=replace(cover, min_score=0.35, min_score_no_part=0.25)),
                                  tiles=_tiles(0.4, 0.3))
    assert len(parts) == 1 and log.coverage_new_part_at == [5] and log.stop_reason == StopReason.COVERED
    parts, log = explore_hotspots(ScriptedRobot(), [], GeometricEstimator(),  # map scores: no score rule
                                  replace(base, coverage=replace(cover, min_score=0.35)),
                                  tiles=_tiles(0.4, 0.3, calibrated=False))
    assert len(parts) == 1 and log.stop_reason == StopReason.COVERED


def test_two_disagreeing_fits_are_settled_by_the_unaccepted_one_then_by_the_later():
    """A tie between two accepted fits goes to the one a fit that failed acceptance agrees with; a
    witness that agrees with neither leaves it to the later round."""
    from houseditto.pipeline.loop.rounds import consensus_round
    from houseditto.types import JointEstimate

    mask = np.ones(4, bool)

    def fit(axis, source="geometry"):
        return JointEstimate("revolute", np.asarray(axis, float) / np.linalg.norm(axis), np.zeros(3), 0.5, mask, mask,
                             source, 1.0)

    right, tilted = fit([1.0, 0.0, 0.0]), fit([1.0, 0.0, 0.6])
    cfg = ExploreConfig()
    assert np.allclose(consensus_round([right, tilted], np.zeros(3), cfg).axis, tilted.axis)  # the later
    witness = fit([1.0, 0.01, 0.0], "geometry, unaccepted")
    settled = consensus_round([right, tilted], np.zeros(3), cfg, [witness])
    assert np.rad2deg(axis_angle_error(settled.axis, right.axis)) < 1e-6
    far = fit([0.0, 1.0, 0.2], "geometry, unaccepted")  # agrees with neither: the later round again
    assert np.allclose(consensus_round([right, tilted], np.zeros(3), cfg, [far]).axis, tilted.axis)


def test_a_round_whose_arc_pins_the_hinge_decides_alone():
    """A dishwasher door: its first round held to an arc that pins the hinge to 0.4°, two refinement
    rounds seen out of view tilted 1.7° and 4.7°, one with an arc too loose to pin it (3°): the part's
    axis is the pinned round's; without the rule (``consensus_arc_tilt_deg=None``) the tilted rounds pull it off."""
    from houseditto.pipeline.loop.rounds import consensus_round
    from houseditto.types import JointEstimate

    mask = np.ones(4, bool)

    def fit(deg, tilt=None):
        axis = np.array([1.0, 0.0, np.tan(np.deg2rad(deg))])
        return JointEstimate("revolute", axis / np.linalg.norm(axis), np.zeros(3), 0.5, mask, mask, "geometry", 1.0,
                             arc_tilt_deg=tilt)

    rounds = [fit(0.0, 0.4), fit(1.7), fit(4.7, 3.0)]
    x = np.array([1.0, 0.0, 0.0])
    assert np.rad2deg(axis_angle_error(consensus_round(rounds, np.zeros(3), ExploreConfig()).axis, x)) < 1e-6
    loose = consensus_round(rounds, np.zeros(3), ExploreConfig(consensus_arc_tilt_deg=None))
    assert np.rad2deg(axis_angle_error(loose.axis, x)) > 1.0
    # no round pinned: every round counts, as before
    unpinned = [fit(0.0), fit(1.7), fit(4.7, 3.0)]
    assert np.rad2deg(axis_angle_error(consensus_round(unpinned, np.zeros(3), ExploreConfig()).axis, x)) > 1.0


def test_one_round_with_its_hinge_line_far_off_does_not_move_the_parts_line():
    """Four rounds agree on a flap's axis; three put its line within 1.5 cm, the fourth 26 cm off (its
    axis held to the contact, not its line): the part's line stays within 1.5 cm."""
    from houseditto.pipeline.loop.rounds import consensus_round
    from houseditto.types import JointEstimate

    mask = np.ones(4, bool)
    offsets = [0.0, 0.012, -0.015, 0.26]
    rounds = [JointEstimate("revolute", np.array([1.0, 0.0, 0.0]), np.array([0.0, 0.0, dz]), 0.4, mask, mask,
                            "geometry", 1.0) for dz in offsets]
    joint = consensus_round(rounds, np.zeros(3), ExploreConfig())
    assert abs(joint.pivot[2]) <= 0.015 and np.allclose(joint.pivot[:2], 0.0)


def test_without_an_accepted_fit_a_part_keeps_its_unaccepted_fit_over_a_later_network_guess():
    """A door's first round fits a hinge but just fails acceptance; its second, out of view, leaves the
    joint to the network alone, which is far off: the part keeps the fit's axis. Without any fit the
    last round's network estimate is all there is."""
    from houseditto.pipeline.loop.rounds import Round, part_from_rounds
    from houseditto.robot import Interaction
    from houseditto.types import JointEstimate

    rng = np.random.default_rng(0)
    xyz = np.c_[np.zeros(200), rng.uniform(0, 0.5, 200), rng.uniform(0, 0.7, 200)]  # a door front, x = 0
    mask = np.ones(len(xyz), bool)
    seen = Interaction.of_arrays(xyz, np.zeros_like(xyz), xyz, np.zeros_like(xyz), xyz[0], xyz[0])

    def round_of(axis, source):
        est = JointEstimate("revolute", np.asarray(axis, float) / np.linalg.norm(axis), np.zeros(3), 0.4, mask, mask,
                            source, 1.0)
        return Round(est, seen, None)

    fitted, guessed = round_of([0.0, 1.0, 0.05], "geometry, unaccepted"), round_of([0.0, 0.05, 1.0], "network")
    cfg = ExploreConfig()
    part = part_from_rounds([fitted, guessed], 0, cfg)
    assert np.rad2deg(axis_angle_error(part.axis, fitted.estimate.axis)) < 1e-6
    assert np.rad2deg(axis_angle_error(part_from_rounds([guessed], 0, cfg).axis, guessed.estimate.axis)) < 1e-6


def test_a_refinement_round_fitted_with_another_joint_type_does_not_change_the_parts_joint():
    """A door opened 0.9 rad about its hinge, then a refinement round read as a 0.22 m slide: the
    part stays a door on the first fit's hinge, its range the door's alone."""
    from houseditto.pipeline.loop.rounds import Round, part_from_rounds
    from houseditto.robot import Interaction
    from houseditto.types import JointEstimate

    rng = np.random.default_rng(1)
    xyz = np.c_[np.zeros(200), rng.uniform(0, 0.5, 200), rng.uniform(0, 0.7, 200)]  # a door front, x = 0
    mask = np.ones(len(xyz), bool)
    seen = Interaction.of_arrays(xyz, np.zeros_like(xyz), xyz, np.zeros_like(xyz), xyz[0], xyz[0])
    door = JointEstimate("revolute", np.array([0.0, 0.0, 1.0]), np.array([0.0, 0.5, 0.0]), 0.9, mask, mask,
                         "geometry", 1.0)
    slide = JointEstimate("prismatic", np.array([1.0, 0.0, 0.0]), np.zeros(3), 0.22, mask, mask, "geometry", 1.0)
    part = part_from_rounds([Round(door, seen, None), Round(slide, seen, None)], 0, ExploreConfig())
    assert part.joint_type == "revolute" and np.rad2deg(axis_angle_error(part.axis, door.axis)) < 1e-6
    assert part.range == (0.0, 0.9)


def test_a_part_merged_from_three_looks_takes_the_consensus_of_their_fits():
    """A tall door found three times (pulled at three heights): the first look's fit is 16° off, the
    others agree within a degree; merged, the part's hinge is theirs, not the first look's."""
    from scipy.spatial.transform import Rotation

    from houseditto.pipeline.scene_model import DiscoveredPart, InteractionRecord

    hinge = np.array([0.0, 0.0, 1.0])
    y, z = np.meshgrid(np.arange(0.0, 0.6, 0.02), np.arange(0.0, 2.0, 0.02))
    door = np.c_[np.zeros(y.size), y.ravel(), z.ravel()]  # its front, 2 cm apart

    def look(height, tilt_deg):
        axis = Rotation.from_rotvec([np.deg2rad(tilt_deg), 0.0, 0.0]).apply(hinge)
        seg = door[np.abs(door[:, 2] - height) < 0.6]  # what the crop at that height saw of it
        c = np.array([0.0, 0.5, height])
        pull = np.array([-1.0, 0.0, 0.0])
        record = InteractionRecord(c, pull, pull, c, c + 0.3 * pull, 0.8, "revolute", axis, np.zeros(3), "geometry")
        return DiscoveredPart(0, "revolute", axis, np.zeros(3), (0.0, 0.8), seg.astype(np.float32),
                              seg.astype(np.float32), 0.8, "geometry", interactions=[record])

    book = PartBook(ExploreConfig())
    for height, tilt in ((1.6, 16.0), (1.0, 1.0), (0.4, -0.5)):
        book.add(look(height, tilt))
    assert len(book.parts) == 1 and len(book.parts[0].interactions) == 3
    assert np.rad2deg(axis_angle_error(book.parts[0].axis, hinge)) < 1.0


def test_a_part_whose_hand_swept_an_arc_is_a_hinge_and_keeps_apart_from_a_slide_below_it():
    """An oven flap turned 51° (its fit just failed acceptance, but the hand swept an arc), then 16°
    more read as a 12 cm slide straight down (an accepted fit): the part is the flap's hinge. Without
    the arc the accepted fit decides. And a hinge known by its arc does not merge into the drawer
    below it, however much their segments overlap; with neither type known it would."""
    from houseditto.pipeline.loop.partbook import find_same_part
    from houseditto.pipeline.loop.rounds import Round, joint_type_of, part_from_rounds
    from houseditto.pipeline.scene_model import DiscoveredPart, InteractionRecord
    from houseditto.robot import Interaction
    from houseditto.types import JointEstimate

    rng = np.random.default_rng(2)
    xyz = np.c_[np.zeros(200), rng.uniform(0, 0.5, 200), rng.uniform(0.3, 0.7, 200)]  # the flap, x = 0
    mask = np.ones(len(xyz), bool)
    seen = Interaction.of_arrays(xyz, np.zeros_like(xyz), xyz, np.zeros_like(xyz), xyz[0], xyz[0])
    flap = JointEstimate("revolute", np.array([0.0, 1.0, 0.0]), np.array([0.0, 0.0, 0.3]), 0.9, mask, mask,
                         "geometry, unaccepted", 1.0, arc_tilt_deg=0.5)
    slide = JointEstimate("prismatic", np.array([0.0, 0.0, -1.0]), np.zeros(3), 0.12, mask, mask, "geometry", 1.0)
    rounds = [Round(flap, seen, None), Round(slide, seen, None)]
    assert joint_type_of(rounds) == "revolute"
    part = part_from_rounds(rounds, 0, ExploreConfig())
    assert part.joint_type == "revolute" and np.rad2deg(axis_angle_error(part.axis, flap.axis)) < 1e-6
    no_arc = [Round(replace(flap, arc_tilt_deg=None), seen, None), Round(slide, seen, None)]
    assert joint_type_of(no_arc) == "prismatic"

    def found(joint_type, source, swept_arc):
        axis = np.array([0.0, 1.0, 0.0]) if joint_type == "revolute" else np.array([-1.0, 0.0, 0.0])
        c = xyz[0]
        record = InteractionRecord(c, axis, axis, c, c, 0.5, joint_type, axis, np.zeros(3), source,
                                   0.5 if swept_arc else None)
        return DiscoveredPart(0, joint_type, axis, np.zeros(3), (0.0, 0.5), xyz.astype(np.float32),
                              xyz.astype(np.float32), 0.5, source, interactions=[record])

    drawer = found("prismatic", "geometry", False)
    assert find_same_part(found("revolute", "geometry, unaccepted", True), [drawer], ExploreConfig()) is None
    assert find_same_part(found("revolute", "geometry, unaccepted", False), [drawer], ExploreConfig()) == 0


def test_a_tall_door_cut_by_two_looks_is_one_part_and_stacked_doors_on_its_hinge_stay_two():
    """A 2 m door seen by two looks whose 1.5 m crops just missed each other (3 cm apart, as val
    apartment 7's room door): two pieces, each seen up to where its look stopped seeing, one part.
    Without what the looks saw, the pieces share no point and stay two. Two stacked doors on one
    hinge line stay two: each look sees the other door beyond its own's edge; so do a tall lower
    door cut by its look and the door above it (16 cm apart, and the upper look sees the lower door)."""
    from houseditto.pipeline.loop.partbook import cut_by_looks
    from houseditto.pipeline.scene_model import DiscoveredPart, seen_extent

    cfg = ExploreConfig()
    hinge = np.array([0.0, 0.0, 1.0])
    y, z = np.meshgrid(np.arange(0.0, 0.6, 0.01), np.arange(0.0, 2.005, 0.01))
    front = np.c_[np.zeros(y.size), y.ravel(), z.ravel()]  # the doors' plane, on 1 cm voxels

    def piece(z_lo, z_hi, look_z):
        """The door spanning z_lo..z_hi as a look centred at height look_z (its crop ±0.75 m) sees it."""
        look = front[np.abs(front[:, 2] - look_z) <= 0.75]
        seg = look[(look[:, 2] >= z_lo - 1e-9) & (look[:, 2] <= z_hi + 1e-9)]
        return DiscoveredPart(0, "revolute", hinge, np.zeros(3), (0.0, 1.2), seg.astype(np.float32),
                              seg.astype(np.float32), 1.2, "geometry",
                              seen_extents=(seen_extent(look, seg, cfg.changed_m),))

    low, high = piece(0.0, 2.0, 0.3), piece(0.0, 2.0, 1.83)
    assert abs(low.segment_xyz[:, 2].max() - 1.05) < 1e-6 and abs(high.segment_xyz[:, 2].min() - 1.08) < 1e-6
    assert cut_by_looks(low, high, cfg) and cut_by_looks(high, low, cfg)
    book = PartBook(cfg)
    assert book.add(low) and not book.add(high)
    assert len(book.parts) == 1 and len(book.parts[0].seen_extents) == 2
    blind = PartBook(cfg)
    assert blind.add(replace(low, seen_extents=())) and blind.add(replace(high, seen_extents=()))
    stacked = PartBook(cfg)
    assert stacked.add(piece(0.0, 0.99, 0.5)) and stacked.add(piece(1.0, 2.0, 1.5))
    assert not cut_by_looks(piece(0.0, 0.99, 0.5), piece(1.0, 2.0, 1.5), cfg)
    assert not cut_by_looks(piece(0.0, 1.2, 0.3), piece(1.21, 2.0, 1.6), cfg)
