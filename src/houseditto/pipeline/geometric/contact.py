"""The gripper's contact as a constraint on a fitted joint.

The contact is a point of the part held by the gripper (:class:`~houseditto.robot.Interaction`): it
moves with the part, so its displacement ``d = contact_after − contact_before`` (the chord) says what
kind of motion the part made. About a hinge every point moves in a plane normal to the axis, so
``d · axis = 0``; along a slide it moves along the axis, so ``d × axis = 0``. The fit's ICP weighs the
contact as one correspondence among the surfaces (``anchor_weight``), and a part swung out of the
cameras' view (a door opened square in one pull, seen edge on) can still fit a hinge tilted by tens
of degrees. When the chord is at least ``contact_min_chord_m`` long and breaks the joint's constraint
by more than ``contact_tolerance_m`` (m, the gripper's accuracy), the joint is moved onto the
constraint by the smallest change: a hinge's axis is projected into the plane normal to the chord
and its axis line into the chord's bisecting plane (the contact then lies as far from the hinge
before as after); a slide's axis becomes the chord's direction. Within the tolerance the fit stands.

The chord leaves a hinge one degree of freedom: its axis may still tilt within the plane normal to
the chord (a kitchen door opened 97° in one pull at depth σ 5 mm, seen edge on after, fitted 21.6°
off with its line through the true hinge). The contact's path (the hand's trajectory) takes it away:
about a hinge the whole path lies in one plane normal to the axis, on a circle about it. When the
path bows at least ``contact_min_bow_m`` from its chord and lies on a circle within the tolerance
(:func:`arc_of`), the part is a hinge: a slide fit takes the arc's hinge (a slide moves its contact
straight, so the fit misread a turn). A hinge fit whose axis the path's points spread along by more
than the hand's noise (``contact_arc_floor_m``, or ``contact_arc_scatter`` times the path's own
scatter about its arc, whichever is larger) takes the arc's normal as its axis and the arc's centre as
its pivot (validation source scene_04: a microwave door opened 95° in one pull, its fit 3.9° off and
its path spread 4 mm along that axis) — when the arc pins the hinge well enough: its plane may tilt by
about that noise over the path's bow (:meth:`Arc.tilt_rad`), and an arc that tilts more than
``contact_arc_max_tilt_deg`` holds nothing (validation source scene_01: a fridge door's arc bowed 2.05
cm, 1 mm off its plane — a tilt of 2.7° — and came out 2.7° off where the fit was 0.5° off).

A straight path says the opposite: a hinge fit whose contact would have bowed from the chord by more
than the tolerance beyond what the path did, while the path kept within the tolerance of its chord
(:func:`refuted_hinge`), misread a slide (validation source scene_06 at depth σ 10 mm: a drawer pulled
30 cm straight, fitted as a 17° turn), and becomes the chord's slide.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from houseditto.conventions import PRISMATIC, REVOLUTE, unit
from houseditto.geometry import Screw


def contact_violation_m(screw: Screw, c0: np.ndarray, c1: np.ndarray) -> float:
    """How far (m) the contact's chord ``c1 − c0`` breaks the joint's constraint: its component along
    a hinge's axis, or across a slide's."""
    d = np.asarray(c1, np.float64) - np.asarray(c0, np.float64)
    along = float(np.dot(d, screw.axis))
    if screw.joint_type == PRISMATIC:
        return float(np.linalg.norm(d - along * screw.axis))
    return abs(along)


def bow_m(points: np.ndarray, c0: np.ndarray, c1: np.ndarray) -> float:
    """How far (m) ``points`` (K, 3) stray from the line through ``c0`` and ``c1`` (3,) at most."""
    chord = unit(np.asarray(c1, np.float64) - np.asarray(c0, np.float64))
    rel = np.asarray(points, np.float64) - np.asarray(c0, np.float64)
    return float(np.linalg.norm(rel - np.outer(rel @ chord, chord), axis=1).max())


@dataclass(frozen=True)
class Arc:
    """The contact's path as a turn about one line: ``normal`` (3,) unit, normal to the path's plane
    (the hinge's direction, either sign); ``centre`` (3,) m, the circle's centre (a point of the
    hinge); ``points`` (K, 3) m, the path, ends included; ``scatter_m``: the points' RMS distance
    from that plane and circle (the hand's noise, as this path shows it); ``bow_m``: the path's
    largest distance from its chord."""

    normal: np.ndarray
    centre: np.ndarray
    points: np.ndarray
    scatter_m: float
    bow_m: float

    def hinge(self) -> Screw:
        """The turn from the path's first point to its last as a revolute screw (axis signed so the
        turn is positive)."""
        u0, u1 = self.points[0] - self.centre, self.points[-1] - self.centre
        turn = np.cross(u0, u1)
        axis = self.normal * np.sign(np.dot(turn, self.normal) + 1e-12)
        return Screw(REVOLUTE, axis, self.centre, float(np.arctan2(abs(np.dot(turn, axis)), np.dot(u0, u1))))

    def noise_m(self, floor_m: float, scatter: float) -> float:
        """The hand's noise (m) as this path shows it: the larger of ``floor_m`` and ``scatter`` times
        the path's scatter."""
        return max(floor_m, scatter * self.scatter_m)

    def tilt_rad(self, floor_m: float, scatter: float) -> float:
        """How far (rad) the arc's normal may be off the true hinge: the hand's noise
        (:meth:`noise_m`) over the path's bow."""
        return float(np.arctan2(self.noise_m(floor_m, scatter), self.bow_m))


def _with_ends(path: np.ndarray, c0: np.ndarray, c1: np.ndarray) -> np.ndarray:
    """The contact's path (K, 3) m with its ends ``c0`` and ``c1`` (3,) put before and after it."""
    return np.vstack([c0[None], np.asarray(path, np.float64).reshape(-1, 3), c1[None]])


def arc_of(path: np.ndarray, c0: np.ndarray, c1: np.ndarray, min_bow_m: float, tolerance_m: float) -> Arc | None:
    """The contact's ``path`` (K, 3) m (with its ends ``c0``, ``c1`` (3,)) as an :class:`Arc`, when it
    bows at least ``min_bow_m`` from its chord and no point lies farther than ``tolerance_m`` from
    the fitted plane and circle; else None (too straight to say, or not a turn about one line)."""
    c0, c1 = np.asarray(c0, np.float64), np.asarray(c1, np.float64)
    pts = _with_ends(path, c0, c1)
    if np.linalg.norm(c1 - c0) < 1e-9:
        return None
    bow = bow_m(pts, c0, c1)
    if bow < min_bow_m:
        return None
    mean = pts.mean(axis=0)
    basis = np.linalg.svd(pts - mean)[2]
    q = (pts - mean) @ basis[:2].T
    # circle x² + y² = 2 a x + 2 b y + c, linear in (a, b, c)
    sol = np.linalg.lstsq(np.column_stack([2 * q, np.ones(len(q))]), (q ** 2).sum(axis=1), rcond=None)[0]
    centre = sol[:2]
    radius = np.sqrt(max(sol[2] + centre @ centre, 0.0))
    off_circle = np.abs(np.linalg.norm(q - centre, axis=1) - radius)
    off_plane = np.abs((pts - mean) @ basis[2])
    if max(off_circle.max(), off_plane.max()) > tolerance_m:
        return None
    scatter = float(np.sqrt(np.mean(off_circle ** 2 + off_plane ** 2)))
    return Arc(basis[2], mean + centre @ basis[:2], pts, scatter, bow)


def refuted_hinge(screw: Screw, path: np.ndarray, c0: np.ndarray, c1: np.ndarray, tolerance_m: float) -> bool:
    """Whether the hand's ``path`` (K, 3) m from ``c0`` to ``c1`` (3,) refutes the hinge ``screw``:
    the path kept within ``tolerance_m`` of its chord, and the hinge would have bowed the contact
    from the chord (the sagitta of its turn) by more than ``tolerance_m`` beyond that."""
    c0, c1 = np.asarray(c0, np.float64), np.asarray(c1, np.float64)
    pts = _with_ends(path, c0, c1)
    seen = bow_m(pts, c0, c1)
    radius = np.linalg.norm(np.cross(c0 - screw.pivot, screw.axis))
    predicted = radius * (1.0 - np.cos(min(abs(screw.state), np.pi) / 2.0))
    return seen <= tolerance_m and predicted > seen + tolerance_m


def held_by_contact(screw: Screw, c0: np.ndarray, c1: np.ndarray, min_chord_m: float,
                    tolerance_m: float, arc: Arc | None = None, arc_floor_m: float = 0.0,
                    arc_scatter: float = 0.0, arc_max_tilt_rad: float = np.pi / 2,
                    path: np.ndarray | None = None) -> Screw:
    """``screw`` moved onto the contact's constraint (module docstring) when the chord from ``c0`` to
    ``c1`` (3,) m is at least ``min_chord_m`` long and breaks it by more than ``tolerance_m``; else
    unchanged. With the contact's path an ``arc`` (:func:`arc_of`), a slide becomes the arc's hinge (a
    slide moves its contact straight), and a hinge is held to the arc instead — unless the path's
    points spread along the hinge's axis by at most ``arc_floor_m`` or ``arc_scatter`` times the arc's
    own scatter, whichever is larger (the fit agrees with the hand within the hand's noise), or the
    arc's tilt (:meth:`Arc.tilt_rad`) exceeds ``arc_max_tilt_rad`` (it bows too little to pin the
    hinge). With a ``path`` (K, 3) that is no arc, a hinge the path refutes (:func:`refuted_hinge`)
    becomes the chord's slide."""
    c0, c1 = np.asarray(c0, np.float64), np.asarray(c1, np.float64)
    if arc is not None:
        if screw.joint_type == PRISMATIC:
            return arc.hinge()
        spread = np.abs((arc.points - c0) @ screw.axis).max()
        if spread <= arc.noise_m(arc_floor_m, arc_scatter) or arc.tilt_rad(arc_floor_m, arc_scatter) > arc_max_tilt_rad:
            return screw
        return replace(screw, axis=arc.normal * np.sign(np.dot(arc.normal, screw.axis) + 1e-12), pivot=arc.centre)
    d = c1 - c0
    length = float(np.linalg.norm(d))
    if length < min_chord_m:
        return screw
    chord = d / length
    if path is not None and screw.joint_type == REVOLUTE and refuted_hinge(screw, path, c0, c1, tolerance_m):
        return Screw(PRISMATIC, chord, screw.pivot, length)
    if contact_violation_m(screw, c0, c1) <= tolerance_m:
        return screw
    if screw.joint_type == PRISMATIC:
        return replace(screw, axis=chord * np.sign(np.dot(chord, screw.axis) + 1e-12))
    across = screw.axis - np.dot(screw.axis, chord) * chord
    if np.linalg.norm(across) < 1e-6:  # an axis along the chord: no nearest hinge to move it to
        return screw
    axis = unit(across)
    pivot = screw.pivot - np.dot(screw.pivot - (c0 + c1) / 2, chord) * chord
    return replace(screw, axis=axis, pivot=pivot)
