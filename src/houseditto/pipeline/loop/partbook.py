"""The parts found so far: is a place already on one, is a new part one already found, merging.

A new part is a found one when its segment overlaps the found part's (points within ``changed_m``)
by ≥ ``merge_overlap``, or by ≥ ``merge_overlap_same_joint`` with the same revolute joint (a tall
door seen in two crops) or when either joint never passed a geometric fit (a poor first look at a
part explored well later); a merged part's joint is the consensus of both explorations' accepted
fits. Two parts whose types are both known (:func:`type_known`: a joint that passed a fit, or a
hinge whose contact swept an arc) and differ are two parts, however much they overlap: on a noisy
scan a dishwasher flap's segment took in most of the drawer under it (validation source scene_05 at
``depth-5mm``: 85% of the drawer's segment), and the merge gave the flap the drawer's prismatic
joint, 89.7° off. Stacked doors on one hinge line share only their edge rows, ~2% of a segment;
stacked drawers, all on parallel axes, share up to ~20% of a front's: two fitted prismatic parts
need ``merge_overlap``.

A door taller (or wider) than a look sees is also one part when two of its pieces, on the same
hinge, meet along it where the looks stopped seeing (:func:`cut_by_looks`): each look saw the part up to the
end of its view (its 1.5 m crop, its cameras' field), and the segments overlap little or not at all.
On val apartments 0, 5, 7 and 8, 5 of 7 extra parts were pieces of 2 m parts cut so: pantry doors,
room doors and a sliding wardrobe panel (a slide, left to the overlap); the default scene of
2026-12-16 reported its pantry door twice. Stacked doors end at their own edges, beside which a look
sees the next door.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from houseditto.conventions import PRISMATIC, REVOLUTE, axis_angle_error, axis_position_error_at_part
from houseditto.pipeline.loop.config import ExploreConfig
from houseditto.pipeline.loop.rounds import consensus_round
from houseditto.pipeline.scene_model import DiscoveredPart, InteractionRecord, near_segments
from houseditto.types import JointEstimate, JointSource


def same_joint(a: DiscoveredPart, b: DiscoveredPart, cfg: ExploreConfig, line_m: float | None = None) -> bool:
    """Same joint type and axis line (within ``same_joint_deg``; revolute: within ``line_m`` at ``a``,
    default ``same_joint_m``)."""
    if a.joint_type != b.joint_type or np.rad2deg(axis_angle_error(a.axis, b.axis)) > cfg.same_joint_deg:
        return False
    line_m = cfg.same_joint_m if line_m is None else line_m
    return a.joint_type == PRISMATIC or axis_position_error_at_part(a.centre, a.pivot, a.axis, b.pivot,
                                                                    b.axis) <= line_m


def type_known(part: DiscoveredPart) -> bool:
    """Whether the part's joint type is known: an accepted fit's, or a hinge whose contact swept an arc."""
    return part.source == JointSource.GEOMETRY or any(r.swept_arc for r in part.interactions)


def _seen_to_end(end: float, k: int, extents, top: bool, cfg: ExploreConfig) -> bool:
    """Whether a segment's extreme ``end`` along world axis ``k`` (its top when ``top``, else its
    bottom) is, within ``seen_end_m``, as far as one of its looks saw (``extents``: ``(lo, hi)``)."""
    return any(abs(end - (hi[k] if top else lo[k])) <= cfg.seen_end_m for lo, hi in extents)


def _cover(lo_a, hi_a, lo_b, hi_b, widen: float) -> float:
    """How much two intervals overlap, each widened by ``widen`` either side, as a fraction of the narrower."""
    lo_a, hi_a, lo_b, hi_b = lo_a - widen, hi_a + widen, lo_b - widen, hi_b + widen
    return max(0.0, min(hi_a, hi_b) - max(lo_a, lo_b)) / max(min(hi_a - lo_a, hi_b - lo_b), 1e-9)


def cut_by_looks(a: DiscoveredPart, b: DiscoveredPart, cfg: ExploreConfig) -> bool:
    """Whether ``a`` and ``b`` are pieces of one door cut where the looks that saw them stopped seeing
    (module docstring): on one hinge (:func:`same_joint`, lines within ``cut_joint_m``: each piece's
    hinge fitted on its own), side by side along the world axis nearest the hinge
    — across the other two their extents cover each other (``cut_join_cover``) — and where they
    meet, either both end where their looks stopped seeing (``seen_end_m``) at most
    ``cut_join_gap_m`` apart, or they overlap and one of them ends so. False when either's seen
    extents are unknown. (Slides are left to the overlap: two drawers of a chest, stacked on parallel
    axes, read as cut pieces on val apartment 7.)"""
    if a.joint_type != REVOLUTE or not a.seen_extents or not b.seen_extents or \
            not same_joint(a, b, cfg, cfg.cut_joint_m):
        return False
    k = int(np.argmax(np.abs(a.axis)))
    pieces = [(p, p.segment_xyz.min(axis=0), p.segment_xyz.max(axis=0)) for p in (a, b)]
    (_, lo_a, hi_a), (_, lo_b, hi_b) = pieces
    if any(_cover(lo_a[j], hi_a[j], lo_b[j], hi_b[j], cfg.changed_m) < cfg.cut_join_cover
           for j in range(len(lo_a)) if j != k):
        return False
    (low, _, hi_low), (high, lo_high, hi_high) = sorted(pieces, key=lambda piece: piece[1][k])
    if hi_low[k] >= hi_high[k]:
        return False  # one inside the other along the hinge: not side by side
    gap = lo_high[k] - hi_low[k]
    low_cut = _seen_to_end(hi_low[k], k, low.seen_extents, True, cfg)
    high_cut = _seen_to_end(lo_high[k], k, high.seen_extents, False, cfg)
    return (gap <= 0 and (low_cut or high_cut)) or (0 < gap <= cfg.cut_join_gap_m and low_cut and high_cut)


def find_same_part(part: DiscoveredPart, parts: list[DiscoveredPart], cfg: ExploreConfig) -> int | None:
    """Index of the found part that ``part`` is (module docstring), or None: of those it overlaps
    enough, the most overlapped; else the first it is a piece of (:func:`cut_by_looks`)."""
    best, best_overlap, piece_of = None, 0.0, None
    for i, other in enumerate(parts):
        unfitted = part.source != JointSource.GEOMETRY or other.source != JointSource.GEOMETRY
        if part.joint_type != other.joint_type and type_known(part) and type_known(other):
            continue
        overlap = float(near_segments(part.segment_xyz, [other], cfg.changed_m).mean())
        door = part.joint_type == REVOLUTE and same_joint(part, other, cfg)
        enough = cfg.merge_overlap_same_joint if door or unfitted else cfg.merge_overlap
        if overlap >= enough and overlap > best_overlap:
            best, best_overlap = i, overlap
        elif piece_of is None and cut_by_looks(part, other, cfg):
            piece_of = i
    return best if best is not None else piece_of


def _fitted_joint(records: list[InteractionRecord], keep: DiscoveredPart, centre, cfg: ExploreConfig):
    """(axis, pivot) of the consensus (:func:`~houseditto.pipeline.loop.rounds.consensus_round`) of the
    accepted fits of ``keep``'s joint type among ``records``, its axis turned the way ``keep``'s
    points (a prismatic part's pivot: ``centre``); None with fewer than two such fits."""
    def estimate(r: InteractionRecord) -> JointEstimate:
        none = np.zeros(0, bool)
        return JointEstimate(r.joint_type, r.axis, r.pivot, r.state, none, none, r.source, 1.0,
                             arc_tilt_deg=r.arc_tilt_deg)

    fitted = [estimate(r) for r in records if r.source == JointSource.GEOMETRY and r.joint_type == keep.joint_type]
    if len(fitted) < 2:
        return None
    witnesses = [estimate(r) for r in records
                 if r.source == JointSource.UNACCEPTED_FIT and r.joint_type == keep.joint_type]
    joint = consensus_round(fitted, centre, cfg, witnesses)
    return (joint.axis * np.sign(np.dot(joint.axis, keep.axis) + 1e-12),
            joint.pivot if keep.joint_type == REVOLUTE else np.asarray(centre, np.float64))


def merge_parts(a: DiscoveredPart, b: DiscoveredPart, cfg: ExploreConfig) -> DiscoveredPart:
    """One part from two explorations of it: the better-supported part's joint type (accepted
    geometric fit, then more rounds) and, from the accepted fits of that type in both explorations'
    rounds, their consensus joint (a tall door pulled at three heights: one first look 16° off, the
    other fits within 5° of each other, the consensus 1.5°; one such fit: the kept part's joint); the
    union of the segments (on a ``merge_voxel_m`` grid); the wider observed range."""
    from houseditto.sim.camera import voxel_downsample
    from houseditto.types import PointCloud

    support = [(p.source == JointSource.GEOMETRY, p.rounds) for p in (a, b)]
    keep = a if support[0] >= support[1] else b
    both = np.concatenate([a.segment_xyz, b.segment_xyz])
    seg = voxel_downsample(PointCloud(both, np.zeros_like(both)), cfg.merge_voxel_m).xyz
    lo, hi = min(a.range[0], b.range[0]), max(a.range[1], b.range[1])
    records = a.interactions + b.interactions
    merged = replace(keep, id=a.id, segment_xyz=seg, range=(lo, hi), at_limit=a.at_limit or b.at_limit,
                     interactions=records, seen_extents=a.seen_extents + b.seen_extents)
    joint = _fitted_joint(records, keep, merged.centre, cfg)
    return merged if joint is None else replace(merged, axis=joint[0], pivot=joint[1])


def consolidate(parts: list[DiscoveredPart], cfg: ExploreConfig) -> tuple[list[DiscoveredPart], int]:
    """Merge until no two parts are one (a merge grows a segment, which can make it overlap a part
    found earlier); parts renumbered in order. Returns (parts, merges done)."""
    parts, merges = list(parts), 0
    changed = True
    while changed:
        changed = False
        for i in range(len(parts) - 1, 0, -1):
            j = find_same_part(parts[i], parts[:i], cfg)
            if j is not None:
                parts[j] = merge_parts(parts[j], parts.pop(i), cfg)
                merges, changed = merges + 1, True
                break
    return [replace(p, id=k) for k, p in enumerate(parts)], merges


class PartBook:
    """The parts found so far, in the order found (module docstring)."""

    def __init__(self, cfg: ExploreConfig):
        self.cfg = cfg
        self.parts: list[DiscoveredPart] = []
        self._trees: dict[int, tuple] = {}  # id(part) -> (its segment, that segment's k-d tree)

    def covers(self, point: np.ndarray) -> bool:
        """Whether ``point`` (3,) lies within ``skip_near_part_m`` of a found part's segment (each
        segment's k-d tree built once: the loop asks this of every hotspot and grasp it considers)."""
        radius = self.cfg.skip_near_part_m
        return any(self._tree(p).query(point, distance_upper_bound=radius)[0] <= radius for p in self.parts)

    def _tree(self, part: DiscoveredPart):
        """The k-d tree of ``part``'s segment (:func:`~houseditto.pipeline.scene_model.near_segments`'s:
        SciPy's default), rebuilt when the part's segment is another array (a merge replaces it)."""
        from scipy.spatial import cKDTree

        cached = self._trees.get(id(part))
        if cached is None or cached[0] is not part.segment_xyz:
            cached = (part.segment_xyz, cKDTree(part.segment_xyz))
            self._trees[id(part)] = cached
        return cached[1]

    def add(self, part: DiscoveredPart) -> bool:
        """File ``part``: merged into the found part it is (False) or added as a new one (True)."""
        match = find_same_part(part, self.parts, self.cfg)
        if match is None:
            self.parts.append(part)
            return True
        self.parts[match] = merge_parts(self.parts[match], part, self.cfg)
        return False

    def consolidated(self) -> tuple[list[DiscoveredPart], int]:
        """The final parts (no two of them one, renumbered) and the merges that took."""
        return consolidate(self.parts, self.cfg)
