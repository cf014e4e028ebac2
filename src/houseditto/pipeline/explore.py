"""The interaction loop: pull hotspots, keep what moved, refine each part's joint until it settles.

Hotspots are tried in a spread order — the best of every ``spread_cell_m`` floor cell first (cells
by their best score), then every cell's second best, and so on — so that a room of moderately
scored fronts is reached before a wall of high-scoring look-alikes is exhausted. A hotspot is
skipped when it lies on a part already found, and deferred to the end when it faces the same way
within ``defer_near_failure_m`` of a hotspot whose pulls moved nothing (a wardrobe's fixed panel
would otherwise take a try per hotspot while parts elsewhere wait). For each: observe, pull in
the paper's directions (backward, left, right of the surface normal) until one moves; a pull
*succeeds* when the robot sees it — the gripper contact travelled ≥ ``moved_m`` **and** the observed
cloud changed (≥ ``changed_points`` points without a counterpart within ``changed_m``). A success
is characterised (:func:`characterise`): the articulation estimate from the before/after clouds, then
refinement rounds as in the paper — grasp the predicted-mobile point farthest from the estimated
axis, pull along ``u × r`` (prismatic: along ``u``), observe, re-estimate — until the axis changes by
< ``converge_deg`` and the pivot by < ``converge_m``, or ``refine_rounds`` is reached. A refinement
pull that cannot move the contact ``limit_m`` means the part is at its limit (recorded).

The final joint of a part comes from the rounds whose geometric fit was accepted: those whose axis
agrees (≤ 5°) with the medoid axis are averaged — one bad round among three does not decide, and
of two that disagree the later one does; without an accepted fit, the last round's.
The loop stops after ``patience`` tried hotspots in a row found no new part. The scene is reset
to its scanned state after every hotspot (:class:`SimRobot`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from houseditto.conventions import PRISMATIC, REVOLUTE, axis_angle_error, closest_point_on_line, unit
from houseditto.pipeline.hotspots import NMSConfig
from houseditto.pipeline.scene_model import DiscoveredPart, InteractionRecord, near_segments
from houseditto.sim.gripper import pull_directions
from houseditto.types import JointEstimate


@dataclass(frozen=True)
class ExploreConfig:
    """Interaction settings (metres, degrees)."""

    nms: NMSConfig = field(default_factory=lambda: NMSConfig(max_hotspots=1000))
    directions: tuple[str, ...] = ("backward", "left", "right")
    pull_m: float = 0.3
    moved_m: float = 0.05
    changed_m: float = 0.02
    changed_points: int = 30
    skip_near_part_m: float = 0.04
    merge_overlap: float = 0.3
    merge_overlap_same_joint: float = 0.1
    refine_rounds: int = 3
    refine_pull_m: float = 0.2
    converge_deg: float = 1.0
    converge_m: float = 0.01
    limit_m: float = 0.02
    max_hotspots_tried: int = 0
    """Stop after this many attempted hotspots (0: no limit)."""
    patience: int = 150
    """Stop after this many attempted hotspots in a row found no new part (0: never)."""
    defer_near_failure_m: float = 0.25
    defer_normal_deg: float = 30.0
    spread_cell_m: float = 1.0
    """Floor cell size of the spread order (0: best score first over the whole scene)."""


@dataclass
class ExploreLog:
    """Counts of what happened; ``new_part_at`` lists the tried-hotspot count at each new part."""

    tried: int = 0
    succeeded: int = 0
    skipped_on_part: int = 0
    deferred: int = 0
    no_room: int = 0
    merged: int = 0
    pulls: int = 0
    new_part_at: list = field(default_factory=list)
    stopped_early: bool = False

    @property
    def precision(self) -> float:
        return self.succeeded / self.tried if self.tried else float("nan")

    def to_dict(self) -> dict:
        return {"hotspots_tried": self.tried, "hotspots_succeeded": self.succeeded,
                "interaction_precision": self.precision, "skipped_on_found_part": self.skipped_on_part,
                "deferred_near_failure": self.deferred, "no_room": self.no_room,
                "merged_into_found_part": self.merged, "pulls": self.pulls,
                "new_part_at_try": self.new_part_at, "stopped_by_patience": self.stopped_early}


def cloud_changed(before_xyz: np.ndarray, after_xyz: np.ndarray, cfg: ExploreConfig) -> bool:
    from scipy.spatial import cKDTree

    gone = cKDTree(after_xyz).query(before_xyz, distance_upper_bound=cfg.changed_m)[0] > cfg.changed_m
    new = cKDTree(before_xyz).query(after_xyz, distance_upper_bound=cfg.changed_m)[0] > cfg.changed_m
    return int(gone.sum()) + int(new.sum()) >= cfg.changed_points


def orient_opening(est: JointEstimate, contact_before, contact_after) -> JointEstimate:
    """Flip the axis so that the observed contact motion is a positive state (opening)."""
    from dataclasses import replace

    c0, c1 = np.asarray(contact_before, np.float64), np.asarray(contact_after, np.float64)
    motion = c1 - c0
    if est.joint_type == PRISMATIC:
        sign = np.sign(np.dot(est.axis, motion) + 1e-12)
    else:
        sign = np.sign(np.dot(np.cross(est.axis, c0 - est.pivot), motion) + 1e-12)
    return replace(est, axis=est.axis * sign, state=abs(est.state))


def interaction_record(est: JointEstimate, point, normal, direction, contact_before,
                       contact_after) -> InteractionRecord:
    return InteractionRecord(np.asarray(point, np.float64), np.asarray(normal, np.float64), np.asarray(direction),
                             np.asarray(contact_before, np.float64), np.asarray(contact_after, np.float64),
                             float(est.state), est.joint_type, est.axis, est.pivot, est.source)


def _refinement_grasp(est: JointEstimate, before_xyz: np.ndarray, after_xyz: np.ndarray,
                      contact) -> tuple[int, np.ndarray] | None:
    """(index into ``after_xyz``, pull direction) for the next round, or None without mobile points.

    Mobile points that the estimated motion maps back onto a mobile point of the before cloud (within
    1.5 cm) are preferred: interior surfaces revealed by the opening are not the part. When fewer than
    10 qualify (a poor first estimate), any mobile point does — a new round is how it gets better.

    Revolute: the predicted-mobile point ~85% of the part's reach from the estimated axis, near
    mid-height, pulled along ``u × r``; prismatic: the mobile point nearest the last contact, along ``u``."""
    from scipy.spatial import cKDTree

    from houseditto.pipeline.aggregate import motion_of

    if est.mobile_before.sum() < 10:
        return None
    r, t = motion_of(est)
    mobile = np.flatnonzero(est.mobile_after)
    back = (after_xyz[mobile].astype(np.float64) - t) @ r
    consistent = mobile[cKDTree(before_xyz[est.mobile_before]).query(back)[0] < 0.015]
    mobile = consistent if len(consistent) >= 10 else mobile  # a poor estimate maps little back: grasp anyway
    if len(mobile) < 10:
        return None
    pts = after_xyz[mobile].astype(np.float64)
    if est.joint_type == PRISMATIC:
        i = int(np.argmin(np.linalg.norm(pts - contact, axis=1)))
        return int(mobile[i]), est.axis
    foot = est.pivot + np.outer((pts - est.pivot) @ est.axis, est.axis)
    radius = np.linalg.norm(pts - foot, axis=1)
    along = (pts - pts.mean(axis=0)) @ est.axis
    # far from the hinge (85% of the part's reach: a front, not its edge) and mid-height along the axis
    i = int(np.argmin(np.abs(radius - 0.85 * np.percentile(radius, 98)) + 0.5 * np.abs(along)))
    return int(mobile[i]), unit(np.cross(est.axis, pts[i] - foot[i]))


def _changed(a: JointEstimate, b: JointEstimate, centre, cfg: ExploreConfig) -> bool:
    if a.joint_type != b.joint_type or np.rad2deg(axis_angle_error(a.axis, b.axis)) >= cfg.converge_deg:
        return True
    if a.joint_type == PRISMATIC:
        return False
    pa = closest_point_on_line(centre, a.pivot, a.axis)
    pb = closest_point_on_line(centre, b.pivot, b.axis)
    return float(np.linalg.norm(pa - pb)) >= cfg.converge_m


def mobile_segment(est: JointEstimate, xyz: np.ndarray, contact, mask: np.ndarray | None = None) -> np.ndarray:
    """The points of ``xyz`` an estimate calls mobile (``mask``, default ``est.mobile_before``); with
    fewer than 10, those within 5 cm of the contact."""
    mask = est.mobile_before if mask is None else mask
    return xyz[mask] if mask.sum() >= 10 else xyz[np.linalg.norm(xyz - np.asarray(contact), axis=1) < 0.05]


def _consensus_round(estimates: list[JointEstimate], centre, agree_deg: float = 5.0) -> JointEstimate:
    """One joint from several rounds: those whose axis lies within ``agree_deg`` of the medoid axis
    (closest to all others; on a tie the later round) are averaged: axis = mean of the sign-aligned
    axes, pivot = mean of their axis points nearest ``centre``. (Weighting by the motion seen was
    worse: the largest pulls swing the part out of the cameras' view and tilt most often.) Type and
    the other fields come from the largest-motion round."""
    from dataclasses import replace

    cost = [sum(axis_angle_error(e.axis, o.axis) for o in estimates) for e in estimates]
    # two rounds that disagree tie on cost: the later one decides (it started from a part already
    # open and grasped where the estimate said; the first, largest pulls tilt most often)
    medoid = min(zip(cost, range(len(estimates)), estimates), key=lambda c: (round(c[0], 6), -c[1]))[2]
    agree = [e for e in estimates if np.rad2deg(axis_angle_error(e.axis, medoid.axis)) <= agree_deg]
    best = max(agree, key=lambda e: e.state)
    w = np.ones(len(agree))
    axes = np.array([e.axis * np.sign(np.dot(e.axis, best.axis) + 1e-12) for e in agree])
    axis = unit(w @ axes)
    pivots = np.array([closest_point_on_line(centre, e.pivot, e.axis) for e in agree])
    return replace(best, axis=axis, pivot=(w @ pivots) / w.sum())


def characterise(robot, estimator, point, normal, direction, before, after, obs, cfg: ExploreConfig,
                 part_id: int) -> DiscoveredPart:
    """Estimate and refine the joint of the part one successful pull moved (see module docstring).

    The front's normal is carried along by each estimated motion (the grasp of the next round lies on
    the same front), which is steadier than a normal fitted at a point near the front's edge."""
    from houseditto.pipeline.aggregate import motion_of
    from houseditto.pipeline.articulation import camera_eyes

    est = orient_opening(estimator.estimate(before.xyz, before.rgb, after.xyz, after.rgb, obs.contact_before,
                                            obs.contact_after, point, eyes=camera_eyes(before, after)),
                         obs.contact_before, obs.contact_after)
    segment = mobile_segment(est, before.xyz, obs.contact_before)
    rounds = [(est, obs)]
    records = [interaction_record(est, point, normal, direction, obs.contact_before, obs.contact_after)]
    at_limit = False
    contact = obs.contact_after
    n = unit(normal)
    for _ in range(cfg.refine_rounds):
        grasp = _refinement_grasp(est, before.xyz, after.xyz, contact)
        if grasp is None:
            break
        idx, pull_dir = grasp
        p = after.xyz[idx].astype(np.float64)
        n = unit(motion_of(est)[0] @ n)
        before_r = robot.observe(p, n)
        obs_r = robot.pull(p, n, pull_dir, cfg.refine_pull_m)
        if not obs_r.grasped and after.meta.get("camera_eyes"):
            # a poor estimate carries the normal off the front: fit one to the cloud there and retry
            from houseditto.geometry import estimate_normals

            n = estimate_normals(after.xyz, np.asarray(after.meta["camera_eyes"]), at=np.array([idx]))[0]
            before_r = robot.observe(p, n)
            obs_r = robot.pull(p, n, pull_dir, cfg.refine_pull_m)
        if not obs_r.grasped:
            break
        if obs_r.gripper_displacement_m < cfg.limit_m:
            at_limit = True
            break
        after_r = robot.observe(p, n)
        est_r = orient_opening(estimator.estimate(before_r.xyz, before_r.rgb, after_r.xyz, after_r.rgb,
                                                  obs_r.contact_before, obs_r.contact_after, p,
                                                  eyes=camera_eyes(before_r, after_r)),
                               obs_r.contact_before, obs_r.contact_after)
        records.append(interaction_record(est_r, p, n, pull_dir, obs_r.contact_before, obs_r.contact_after))
        rounds.append((est_r, obs_r))
        changed = _changed(est, est_r, segment.mean(axis=0), cfg)
        est, before, after, contact = est_r, before_r, after_r, obs_r.contact_after
        if obs_r.stalled and obs_r.path_length_m < 0.5 * cfg.refine_pull_m:
            at_limit = True
            break
        if not changed:
            break
    fitted = [e for e, _ in rounds if e.source == "geometry"]
    final = _consensus_round(fitted, segment.mean(axis=0)) if fitted else rounds[-1][0]
    # the observed range: every round's motion expressed along the final axis
    total = sum(e.state * np.sign(np.dot(e.axis, final.axis) + 1e-12) for e, _ in rounds)
    centre = segment.mean(axis=0).astype(np.float64)
    pivot = closest_point_on_line(centre, final.pivot, final.axis) if final.joint_type == REVOLUTE else centre
    lo, hi = sorted((0.0, float(total)))
    opened = after.xyz[est.mobile_after] if est.mobile_after.any() else segment
    return DiscoveredPart(part_id, final.joint_type, unit(final.axis), pivot, (lo, hi), segment.astype(np.float32),
                          opened.astype(np.float32), float(total), final.source, at_limit, len(rounds),
                          interactions=records)


def explore_hotspots(robot, hotspots, estimator, cfg: ExploreConfig = ExploreConfig(),
                     progress: bool = False) -> tuple[list[DiscoveredPart], ExploreLog]:
    """Run the interaction loop (module docstring) over ``hotspots`` (best first)."""
    from collections import deque

    from tqdm import tqdm

    parts: list[DiscoveredPart] = []
    log = ExploreLog()
    queue, later = deque(spread_order(hotspots, cfg.spread_cell_m)), deque()
    failed_points, failed_normals = np.zeros((0, 3)), np.zeros((0, 3))  # hotspots whose pulls moved nothing
    cos_defer = np.cos(np.deg2rad(cfg.defer_normal_deg))
    bar = tqdm(total=len(hotspots), desc="interact", unit="hotspot", disable=not progress)
    while queue or later:
        fresh = bool(queue)
        h = queue.popleft() if fresh else later.popleft()
        if fresh and np.any((np.linalg.norm(failed_points - h.point, axis=1) < cfg.defer_near_failure_m)
                            & (failed_normals @ h.normal > cos_defer)):
            later.append(h)
            log.deferred += 1
            continue
        bar.update()
        if cfg.max_hotspots_tried and log.tried >= cfg.max_hotspots_tried:
            break
        if cfg.patience and log.tried - (log.new_part_at[-1] if log.new_part_at else 0) >= cfg.patience:
            log.stopped_early = True
            break
        if parts and near_segments(h.point[None], parts, cfg.skip_near_part_m)[0]:
            log.skipped_on_part += 1
            continue
        log.tried += 1
        before = robot.observe(h.point, h.normal)
        dirs = pull_directions(h.normal)
        moved = None
        for name in cfg.directions:
            obs = robot.pull(h.point, h.normal, dirs[name], cfg.pull_m)
            log.pulls += 1
            if not obs.grasped:
                log.no_room += 1
                break
            if obs.gripper_displacement_m >= cfg.moved_m:
                after = robot.observe(h.point, h.normal)
                if cloud_changed(before.xyz, after.xyz, cfg):
                    moved = (name, obs, after)
                break
        if moved is not None:
            log.succeeded += 1
            name, obs, after = moved
            part = characterise(robot, estimator, h.point, h.normal, dirs[name], before, after, obs, cfg,
                                len(parts))
            match = find_same_part(part, parts, cfg)
            if match is None:
                parts.append(part)
                log.new_part_at.append(log.tried)
            else:
                log.merged += 1
                parts[match] = merge_parts(parts[match], part)
        else:
            failed_points = np.vstack([failed_points, h.point])
            failed_normals = np.vstack([failed_normals, h.normal])
        robot.reset()
        bar.set_postfix(tried=log.tried, parts=len(parts), skipped=log.skipped_on_part)
    bar.close()
    parts, merges = consolidate(parts, cfg)
    log.merged += merges
    return parts, log


def spread_order(hotspots: list, cell_m: float) -> list:
    """``hotspots`` (best score first) reordered by (rank within their floor cell of ``cell_m``, score):
    every cell's best, then every cell's second best, ... (``cell_m`` ≤ 0: unchanged)."""
    if cell_m <= 0 or not hotspots:
        return list(hotspots)
    cells = [tuple(np.floor(h.point[:2] / cell_m).astype(int)) for h in hotspots]
    seen: dict = {}
    ranks = []
    for c in cells:
        ranks.append(seen.get(c, 0))
        seen[c] = ranks[-1] + 1
    order = sorted(range(len(hotspots)), key=lambda i: (ranks[i], -hotspots[i].score))
    return [hotspots[i] for i in order]


def same_joint(a: DiscoveredPart, b: DiscoveredPart, angle_deg: float = 3.0, distance_m: float = 0.02) -> bool:
    """Same joint type and axis line (revolute: within ``distance_m`` of each other at ``a``)."""
    from houseditto.conventions import axis_position_error_at_part

    if a.joint_type != b.joint_type or np.rad2deg(axis_angle_error(a.axis, b.axis)) > angle_deg:
        return False
    return a.joint_type == PRISMATIC or axis_position_error_at_part(a.centre, a.pivot, a.axis, b.pivot,
                                                                    b.axis) <= distance_m


def find_same_part(part: DiscoveredPart, parts: list[DiscoveredPart], cfg: ExploreConfig) -> int | None:
    """Index of the found part that ``part`` is: its segment overlaps ``part``'s (points within
    ``changed_m``) by ≥ ``merge_overlap``, or by ≥ ``merge_overlap_same_joint`` with the same
    revolute joint (a tall door seen in two crops), or when either joint never passed a geometric
    fit (a poor first look at a part explored well later); or None. (Stacked doors on one hinge line
    share only their edge rows, ~2% of a segment; stacked drawers, all on parallel axes, share up to
    ~20% of a front's: two fitted prismatic parts need ``merge_overlap``.)"""
    best, best_overlap = None, 0.0
    for i, other in enumerate(parts):
        overlap = float(near_segments(part.segment_xyz, [other], cfg.changed_m).mean())
        door = part.joint_type == REVOLUTE and same_joint(part, other)
        unfitted = part.source != "geometry" or other.source != "geometry"  # its joint never passed a fit
        enough = cfg.merge_overlap_same_joint if door or unfitted else cfg.merge_overlap
        if overlap >= enough and overlap > best_overlap:
            best, best_overlap = i, overlap
    return best


def consolidate(parts: list[DiscoveredPart], cfg: ExploreConfig) -> tuple[list[DiscoveredPart], int]:
    """Merge until no two parts are one (a merge grows a segment, which can make it overlap a part
    found earlier); parts renumbered in order. Returns (parts, merges done)."""
    from dataclasses import replace

    parts, merges = list(parts), 0
    changed = True
    while changed:
        changed = False
        for i in range(len(parts) - 1, 0, -1):
            j = find_same_part(parts[i], parts[:i], cfg)
            if j is not None:
                parts[j] = merge_parts(parts[j], parts.pop(i))
                merges, changed = merges + 1, True
                break
    return [replace(p, id=k) for k, p in enumerate(parts)], merges


def merge_parts(a: DiscoveredPart, b: DiscoveredPart) -> DiscoveredPart:
    """One part from two explorations of it: the better-supported joint (accepted geometric fit,
    then more rounds), the union of the segments (on a 1 cm grid), the wider observed range."""
    from dataclasses import replace

    from houseditto.sim.camera import voxel_downsample
    from houseditto.types import PointCloud

    keep = a if (a.source == "geometry", a.rounds) >= (b.source == "geometry", b.rounds) else b
    both = np.concatenate([a.segment_xyz, b.segment_xyz])
    seg = voxel_downsample(PointCloud(both, np.zeros_like(both)), 0.01).xyz
    lo, hi = min(a.range[0], b.range[0]), max(a.range[1], b.range[1])
    return replace(keep, id=a.id, segment_xyz=seg, range=(lo, hi), at_limit=a.at_limit or b.at_limit,
                   interactions=a.interactions + b.interactions)
