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
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from houseditto.conventions import PRISMATIC, unit
from houseditto.geometry import Screw


def contact_violation_m(screw: Screw, c0: np.ndarray, c1: np.ndarray) -> float:
    """How far (m) the contact's chord ``c1 − c0`` breaks the joint's constraint: its component along
    a hinge's axis, or across a slide's."""
    d = np.asarray(c1, np.float64) - np.asarray(c0, np.float64)
    along = float(np.dot(d, screw.axis))
    if screw.joint_type == PRISMATIC:
        return float(np.linalg.norm(d - along * screw.axis))
    return abs(along)


def held_by_contact(screw: Screw, c0: np.ndarray, c1: np.ndarray, min_chord_m: float,
                    tolerance_m: float) -> Screw:
    """``screw`` moved onto the contact's constraint (module docstring) when the chord from ``c0`` to
    ``c1`` (3,) m is at least ``min_chord_m`` long and breaks it by more than ``tolerance_m``; else
    unchanged."""
    c0, c1 = np.asarray(c0, np.float64), np.asarray(c1, np.float64)
    d = c1 - c0
    length = float(np.linalg.norm(d))
    if length < min_chord_m or contact_violation_m(screw, c0, c1) <= tolerance_m:
        return screw
    chord = d / length
    if screw.joint_type == PRISMATIC:
        return replace(screw, axis=chord * np.sign(np.dot(chord, screw.axis) + 1e-12))
    across = screw.axis - np.dot(screw.axis, chord) * chord
    if np.linalg.norm(across) < 1e-6:  # an axis along the chord: no nearest hinge to move it to
        return screw
    axis = unit(across)
    pivot = screw.pivot - np.dot(screw.pivot - (c0 + c1) / 2, chord) * chord
    return replace(screw, axis=axis, pivot=pivot)
