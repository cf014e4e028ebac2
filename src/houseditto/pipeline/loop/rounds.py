"""From the rounds of interaction with one part to the part: its joint, segment and observed range.

Used alike by the robot's loop (a first pull and its refinement rounds) and by recorded input (one
round per recorded interaction). A joint has one type (:func:`joint_type_of`): a hinge when the
gripper's contact swept an arc in any round, else the first accepted fit's (validation source
scene_04 at ``depth-2mm``: an oven flap turned 51°, then 16° more read as a slide 12 cm straight
down, 88.6° off). The part's joint comes from the rounds of that type whose geometric fit was
accepted — only those whose hand's arc pins the hinge, when there are any — and those whose axis
agrees (≤ ``consensus_agree_deg``) with the medoid axis are averaged: one bad round among three does
not decide, and of two that disagree the later one does. Without an
accepted fit, the same from the fits that failed acceptance but still explained the scene better than
the network's motion (``JointSource.UNACCEPTED_FIT``); only without any fit, the last round's network
estimate (the network alone is tens of degrees off on val interactions, a poor fit a few: an oven's
drop-down door, fitted within 3° in its first round and left to the network in its second, out of
view, came out side-hinged).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from houseditto.conventions import PRISMATIC, REVOLUTE, axis_angle_error, closest_point_on_line, unit
from houseditto.pipeline.loop.config import ExploreConfig
from houseditto.pipeline.scene_model import DiscoveredPart, InteractionRecord, seen_extent
from houseditto.robot import Interaction
from houseditto.types import JointEstimate, JointSource


@dataclass(frozen=True)
class Round:
    """One interaction with a part and its joint estimate (oriented so that the motion is opening)."""

    estimate: JointEstimate
    interaction: Interaction
    record: InteractionRecord


def orient_opening(est: JointEstimate, contact_before, contact_after) -> JointEstimate:
    """Flip the axis so that the observed contact motion is a positive state (opening)."""
    c0, c1 = np.asarray(contact_before, np.float64), np.asarray(contact_after, np.float64)
    motion = c1 - c0
    if est.joint_type == PRISMATIC:
        sign = np.sign(np.dot(est.axis, motion) + 1e-12)
    else:
        sign = np.sign(np.dot(np.cross(est.axis, c0 - est.pivot), motion) + 1e-12)
    return replace(est, axis=est.axis * sign, state=abs(est.state))


def estimate_round(estimator, interaction: Interaction, point, normal, direction) -> Round:
    """Estimate the joint of ``interaction`` (grasped at ``point`` (3,) on a surface facing ``normal``,
    pulled along ``direction``) and record it."""
    i = interaction
    est = orient_opening(estimator.estimate(i, point), i.contact_before, i.contact_after)
    record = InteractionRecord(np.asarray(point, np.float64), np.asarray(normal, np.float64), np.asarray(direction),
                               np.asarray(i.contact_before, np.float64), np.asarray(i.contact_after, np.float64),
                               float(est.state), est.joint_type, est.axis, est.pivot, est.source, est.arc_tilt_deg)
    return Round(est, interaction, record)


def mobile_segment(est: JointEstimate, xyz: np.ndarray, contact, cfg: ExploreConfig,
                   mask: np.ndarray | None = None) -> np.ndarray:
    """The points of ``xyz`` an estimate calls mobile (``mask``, default ``est.mobile_before``); with
    fewer than ``min_mobile_points``, those within ``fallback_segment_m`` of the contact."""
    mask = est.mobile_before if mask is None else mask
    if mask.sum() >= cfg.min_mobile_points:
        return xyz[mask]
    return xyz[np.linalg.norm(xyz - np.asarray(contact), axis=1) < cfg.fallback_segment_m]


def consensus_round(estimates: list[JointEstimate], centre, cfg: ExploreConfig,
                    witnesses: tuple[JointEstimate, ...] | list[JointEstimate] = ()) -> JointEstimate:
    """One joint from several rounds: those whose axis lies within ``consensus_agree_deg`` of the
    medoid axis (closest to all others) are averaged: axis = mean of the sign-aligned axes, pivot =
    the (per-coordinate) median of their axis points nearest ``centre`` — a round whose hinge line lay
    far off, its axis held to the contact (:mod:`~houseditto.pipeline.geometric.contact`) but not its
    line, does not move the part's line among three or more (a dishwasher flap's 26 cm round among
    three within 1.5 cm put its mean 9.5 cm off). A tie (two rounds that disagree) goes to the round
    more of the ``witnesses`` agree with (within ``consensus_agree_deg``: fits of the same part that
    failed acceptance, weaker evidence but evidence; a witness far from both says nothing), then to
    the later round. (Weighting by the motion seen was worse: the largest pulls
    swing the part out of the cameras' view and tilt most often.) When some rounds' hand swept an arc
    whose tilt is at most ``consensus_arc_tilt_deg``, only those rounds count. Type and the other
    fields come from the largest-motion round."""
    if cfg.consensus_arc_tilt_deg is not None:
        pinned = [e for e in estimates if e.swept_arc and e.arc_tilt_deg <= cfg.consensus_arc_tilt_deg]
        estimates = pinned or estimates
    cost = [sum(axis_angle_error(e.axis, o.axis) for o in estimates) for e in estimates]
    agree_rad = np.deg2rad(cfg.consensus_agree_deg)
    support = [sum(axis_angle_error(e.axis, w.axis) <= agree_rad for w in witnesses) for e in estimates]
    # the later round wins the last tie: it started from a part already open and grasped where the
    # estimate said; the first, largest pulls tilt most often
    tie = cfg.consensus_tie_decimals
    medoid = estimates[min(range(len(estimates)), key=lambda i: (round(cost[i], tie), -support[i], -i))]
    agree = [e for e in estimates if axis_angle_error(e.axis, medoid.axis) <= agree_rad]
    best = max(agree, key=lambda e: e.state)
    axes = np.array([e.axis * np.sign(np.dot(e.axis, best.axis) + 1e-12) for e in agree])
    pivots = np.array([closest_point_on_line(centre, e.pivot, e.axis) for e in agree])
    return replace(best, axis=unit(axes.sum(axis=0)), pivot=np.median(pivots, axis=0))


def joint_type_of(rounds: list[Round]) -> str:
    """A joint has one type: a hinge when the gripper's contact swept an arc in any round (a slide
    moves it straight), else the first accepted fit's, else the first fit's (accepted or not), else
    the last round's."""
    if any(r.estimate.swept_arc for r in rounds):
        return REVOLUTE
    fits = [r.estimate for r in rounds if r.estimate.source in (JointSource.GEOMETRY, JointSource.UNACCEPTED_FIT)]
    accepted = [e for e in fits if e.source == JointSource.GEOMETRY]
    return (accepted or fits or [rounds[-1].estimate])[0].joint_type


def part_from_rounds(rounds: list[Round], part_id: int, cfg: ExploreConfig,
                     at_limit: bool = False) -> DiscoveredPart | None:
    """The part the ``rounds`` (first one first) moved: its segment is what the first estimate calls
    mobile in the first before cloud, its joint the consensus of the accepted fits of its type
    (:func:`joint_type_of`), else of the unaccepted ones (module docstring), its range the motion of every
    round of the final type expressed along the final axis (a refinement round fitted with another
    type moved something else or was misread: a base cabinet door of val apartment 3 opened 51°,
    then read as sliding 22 cm at ``depth-2mm``, and the tie went to the later round), and its
    opened points what the last estimate calls mobile in the last after cloud, its seen extent the
    first before cloud's around it (:func:`~houseditto.pipeline.scene_model.seen_extent`). None when the segment
    has fewer than ``min_mobile_points`` points (nothing seen moved where the contact was: no part
    to report)."""
    first = rounds[0]
    segment = mobile_segment(first.estimate, first.interaction.before.cloud.xyz, first.interaction.contact_before, cfg)
    if len(segment) < cfg.min_mobile_points:
        return None
    centre = segment.mean(axis=0).astype(np.float64)
    kind = joint_type_of(rounds)
    fitted = [r.estimate for r in rounds if r.estimate.source == JointSource.GEOMETRY and r.estimate.joint_type == kind]
    unaccepted = [r.estimate for r in rounds
                  if r.estimate.source == JointSource.UNACCEPTED_FIT and r.estimate.joint_type == kind]
    if fitted:
        final = consensus_round(fitted, centre, cfg, unaccepted)
    elif unaccepted:
        final = consensus_round(unaccepted, centre, cfg)
    else:
        final = next((r.estimate for r in reversed(rounds) if r.estimate.joint_type == kind), rounds[-1].estimate)
    total = sum(r.estimate.state * np.sign(np.dot(r.estimate.axis, final.axis) + 1e-12) for r in rounds
                if r.estimate.joint_type == final.joint_type)
    pivot = closest_point_on_line(centre, final.pivot, final.axis) if final.joint_type == REVOLUTE else centre
    lo, hi = sorted((0.0, float(total)))
    last = rounds[-1]
    mobile_after = last.estimate.mobile_after
    opened = last.interaction.after.cloud.xyz[mobile_after] if mobile_after.any() else segment
    seen = seen_extent(first.interaction.before.cloud.xyz, segment, cfg.changed_m)
    return DiscoveredPart(part_id, final.joint_type, unit(final.axis), pivot, (lo, hi), segment.astype(np.float32),
                          opened.astype(np.float32), float(total), final.source, at_limit, len(rounds),
                          interactions=[r.record for r in rounds], seen_extents=(seen,))
