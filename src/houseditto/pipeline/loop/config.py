"""The interaction loop's settings: every threshold it uses, with its unit and why it has its value."""

from __future__ import annotations

from dataclasses import dataclass, field

from houseditto.conventions import PULL_M
from houseditto.pipeline.fronts import FrontConfig
from houseditto.pipeline.hotspots import NMSConfig
from houseditto.pipeline.loop.adaptation import AdaptConfig
from houseditto.pipeline.loop.coverage import CoverageConfig
from houseditto.pipeline.loop.regions import RegionConfig


@dataclass(frozen=True)
class ExploreConfig:
    """Interaction settings (metres, degrees, counts)."""

    nms: NMSConfig = field(default_factory=lambda: NMSConfig(max_hotspots=1000))
    """Point NMS of the hotspots the loop may try (it looks at up to 1000: the queue, not the map, decides)."""
    fronts: FrontConfig = field(default_factory=FrontConfig)
    """The hotspots on the back and sides of a free-standing object are dropped (:mod:`~houseditto.pipeline.fronts`)."""
    directions: tuple[str, ...] = ("backward", "left", "right")
    """Pull directions tried at a hotspot, in order, relative to its surface normal (the paper's three)."""
    pull_m: float = PULL_M
    """How far the gripper's contact is pulled at a hotspot (m)."""
    moved_m: float = 0.05
    """A pull moved something when the contact travelled at least this far (m)."""
    changed_m: float = 0.02
    """A point changed when the other cloud has no point within this distance (m); also the distance
    within which two parts' segments overlap."""
    changed_points: int = 30
    """A pull succeeded when at least this many points changed between the before and after clouds."""
    settle_on_m: float = 0.015
    """A hotspot within this distance of a point of the close look taken before the pull lies on a
    surface the robot sees and is pulled where it is (m; the look's 1 cm voxels put every exact surface
    point within ~0.9 cm of one). Farther, the scan placed it off the surface (depth noise grows with
    range: σ 5 mm at 1 m is 4.5 cm at 3 m) and it is first settled onto the seen surface
    (:func:`~houseditto.pipeline.loop.trial.settle_on_surface`)."""
    settle_reach_m: float = 0.08
    """Settling looks for the seen surface at most this far from the hotspot, along its normal line
    either side (m) ..."""
    settle_line_m: float = 0.015
    """... among the close look's points within this distance of that line (m) ..."""
    settle_min_points: int = 5
    """... and moves it only when at least this many lie there (and as many fit its normal)."""
    settle_normal_m: float = 0.05
    """A settled hotspot's normal: the close look's points within this radius of it (m), by PCA,
    pointing the scan normal's way."""
    skip_near_part_m: float = 0.02
    """A hotspot (or coverage grasp) within this distance of a found part's segment is skipped (m).
    On the validation source, of the candidates skipped with 4 cm, 98% of those within 1.5 cm of a
    segment lay on that part, but of those 1.5–4 cm away only 9 of 35: 15 lay on a neighbouring
    part, beside a strip of it the found part's segment had taken in (a drawer pulled out hides the
    top of the one below; its place, unseen, is not evidence that it stayed). 2 cm: 84 of 94 parts
    in 278 tries (83 in 269 with 4 cm), val apartments 0–3 125 of 134 in 420 tries (125 in 414)."""
    merge_overlap: float = 0.3
    """Fraction of a new part's segment lying on a found part (within ``changed_m``) that makes them one."""
    merge_overlap_same_joint: float = 0.1
    """The lower overlap that suffices when both parts turn about the same revolute joint (a tall door
    seen in two crops) or either joint never passed a geometric fit."""
    seen_end_m: float = 0.02
    """A segment ends where its look stopped seeing (its crop, its cameras' view) when the look saw
    no point within this distance beyond its end in its column
    (:func:`~houseditto.pipeline.scene_model.seen_extent`; m, two of the look's 1 cm voxels): the
    part may go on beyond what the look saw."""
    cut_join_gap_m: float = 0.04
    """Two doors on one hinge, side by side along it, each ending where its look stopped seeing where
    they meet, with at most this gap between them (m; crops that just missed each other: val apartment
    7's room door, 3 cm), are one door cut by the looks
    (:func:`~houseditto.pipeline.loop.partbook.cut_by_looks`); overlapping, one such end suffices ..."""
    cut_joint_m: float = 0.05
    """... when their hinge lines pass within this distance of each other at the part (m; each piece's
    hinge is fitted on its own: val apartment 0's pantry door, 2.1 cm) ..."""
    cut_join_cover: float = 0.5
    """... when, across the other two axes, their extents (each widened by ``changed_m``) overlap by
    at least this fraction of the narrower one's: the same front."""
    same_joint_deg: float = 3.0
    """Two joints are the same when their axes lie within this angle (degrees) ..."""
    same_joint_m: float = 0.02
    """... and, revolute, their axis lines pass within this distance of each other at the part (m)."""
    merge_voxel_m: float = 0.01
    """Merged segments are thinned on a grid of this cell size (m)."""
    refine_rounds: int = 3
    """Refinement rounds after the first successful pull (the paper's re-grasp and pull again)."""
    refine_pull_m: float = 0.2
    """How far a refinement pull moves the contact (m)."""
    converge_deg: float = 1.0
    """Refinement stops when the axis changed by less than this between rounds (degrees) ..."""
    converge_m: float = 0.01
    """... and, revolute, the axis point nearest the part moved less than this (m)."""
    limit_m: float = 0.02
    """A refinement pull whose contact moves less than this means the part is at its limit (m)."""
    stall_fraction: float = 0.5
    """A refinement pull that stalled before this fraction of ``refine_pull_m`` also means a limit."""
    min_mobile_points: int = 10
    """An estimate calling fewer points mobile gives no refinement grasp and no segment of its own."""
    consistent_m: float = 0.015
    """A refinement grasp prefers mobile points the estimated motion maps back onto a mobile point of
    the before cloud within this distance (m): interior surfaces revealed by the opening are not the part."""
    grasp_reach_fraction: float = 0.85
    """A door is re-grasped this fraction of the part's reach out from the estimated hinge (a front, not its edge)."""
    grasp_reach_percentile: float = 98.0
    """The part's reach from the hinge: this percentile of its mobile points' distances (robust to strays)."""
    grasp_height_weight: float = 0.5
    """Weight of the distance along the axis from the part's middle in choosing a door's grasp (prefers mid-height)."""
    fallback_segment_m: float = 0.05
    """Without enough mobile points, the segment is the points within this distance of the contact (m)."""
    consensus_agree_deg: float = 5.0
    """Rounds whose axis lies within this angle of the medoid axis are averaged into the part's joint (degrees)."""
    consensus_tie_decimals: int = 6
    """Medoid costs (rad) equal to this many decimals tie; the round closer to the fits that failed
    acceptance, then the later round, decides."""
    consensus_arc_tilt_deg: float | None = 2.0
    """Rounds whose hand swept an arc that pins the hinge to within this (deg: the arc's tilt, the
    hand's noise over its bow) decide the part's joint alone when there are any: the hand's path is
    proprioception, the clouds of a part swung out of view are not (val apartment 0: a dishwasher
    door's arc round exact, averaged with refinement rounds tilted 1.7° and 4.7°; the arcs of scene_01's
    fridge doors, 2.6° and 2.7°, do not decide). None: every round."""
    max_hotspots_tried: int = 0
    """Stop after this many attempted hotspots (0: no limit)."""
    patience: int = 150
    """Stop after this many attempted hotspots in a row found no new part (0: never)."""
    defer_near_failure_m: float = 0.25
    """A hotspot within this distance of one whose pulls moved nothing, facing the same way, is deferred:
    tried after every fresh one, if at all (``max_deferred_tries``) (m)."""
    max_deferred_tries: int | None = None
    """Deferred hotspots tried before the hotspot phase ends (None: every one; 0: none). On the
    validation source none found 84 of 94 parts in 639 tries, against 83 in 651 with every one tried:
    their 124 tries found no new part, but the coverage phase spent most of what they saved
    (``results/generalisation/validation_source/experiments/``); on val apartments 0–3, 49 of 652 tries
    were deferred ones and found one new part."""
    defer_normal_deg: float = 30.0
    """Facing the same way: normals within this angle (degrees)."""
    spread_cell_m: float = 1.0
    """Floor cell size of the spread order (0: best score first over the whole scene)."""
    static_regions: RegionConfig = field(default_factory=RegionConfig)
    """Planar regions where pulling moved nothing: their other candidates' scores are discounted
    (Bayes' rule) and those below ``min_score`` skipped (:mod:`~houseditto.pipeline.loop.regions`)."""
    coverage: CoverageConfig = field(default_factory=CoverageConfig)
    """After the hotspots: the planar regions no hotspot reached (:mod:`~houseditto.pipeline.loop.coverage`)."""
    adapt: AdaptConfig = field(default_factory=AdaptConfig)
    """Test-time re-ranking by this scene's outcomes (:mod:`~houseditto.pipeline.loop.adaptation`)."""
