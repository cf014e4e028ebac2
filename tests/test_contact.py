"""The gripper contact's chord as a constraint on a fitted joint (pipeline/geometric/contact.py)."""

import numpy as np
from scipy.spatial.transform import Rotation

from houseditto.conventions import PRISMATIC, REVOLUTE, axis_angle_error, closest_point_on_line
from houseditto.geometry import Screw
from houseditto.pipeline.geometric.contact import contact_violation_m, held_by_contact

HINGE = np.array([0.0, 0.0, 1.0])
PIVOT = np.array([1.0, 2.0, 0.5])


def _door_contacts(angle_deg=60.0, radius=0.4):
    """A contact on a door hinged about the vertical line through PIVOT, before and after it opened."""
    c0 = PIVOT + np.array([radius, 0.0, 0.3])
    r = Rotation.from_rotvec(HINGE * np.deg2rad(angle_deg)).as_matrix()
    return c0, PIVOT + r @ (c0 - PIVOT)


def _tilted(axis, towards, deg):
    """``axis`` turned by ``deg`` towards the unit direction ``towards``."""
    t = np.deg2rad(deg)
    return np.cos(t) * axis + np.sin(t) * towards


def test_a_hinge_tilted_along_the_chord_is_set_upright():
    c0, c1 = _door_contacts()
    chord = (c1 - c0) / np.linalg.norm(c1 - c0)
    tilted = Screw(REVOLUTE, _tilted(HINGE, chord, 18.0), PIVOT + 0.05 * chord, np.deg2rad(60))
    assert contact_violation_m(tilted, c0, c1) > 0.1
    held = held_by_contact(tilted, c0, c1, 0.03, 0.005)
    assert np.rad2deg(axis_angle_error(held.axis, HINGE)) < 1e-6
    assert contact_violation_m(held, c0, c1) < 1e-9
    # the contact lies as far from the hinge before as after
    r0 = np.linalg.norm(c0 - closest_point_on_line(c0, held.pivot, held.axis))
    r1 = np.linalg.norm(c1 - closest_point_on_line(c1, held.pivot, held.axis))
    assert abs(r0 - r1) < 1e-9 and abs(r0 - 0.4) < 1e-9
    assert held.state == tilted.state


def test_a_fit_within_the_tolerance_stands():
    c0, c1 = _door_contacts()
    chord = (c1 - c0) / np.linalg.norm(c1 - c0)
    slight = Screw(REVOLUTE, _tilted(HINGE, chord, 0.5), PIVOT, np.deg2rad(60))
    assert 0 < contact_violation_m(slight, c0, c1) < 0.005
    assert held_by_contact(slight, c0, c1, 0.03, 0.005) is slight


def test_a_short_chord_says_nothing():
    c0, c1 = _door_contacts(angle_deg=3.0)
    chord = (c1 - c0) / np.linalg.norm(c1 - c0)
    tilted = Screw(REVOLUTE, _tilted(HINGE, chord, 30.0), PIVOT, np.deg2rad(3))
    assert np.linalg.norm(c1 - c0) < 0.03 and contact_violation_m(tilted, c0, c1) > 0.005
    assert held_by_contact(tilted, c0, c1, 0.03, 0.005) is tilted


def test_a_slide_off_its_chord_is_turned_onto_it():
    c0 = np.array([0.2, 0.0, 0.6])
    c1 = c0 + 0.3 * np.array([0.0, -1.0, 0.0])
    off = Screw(PRISMATIC, np.array([np.sin(np.deg2rad(5)), np.cos(np.deg2rad(5)), 0.0]), c0, 0.3)
    assert contact_violation_m(off, c0, c1) > 0.02
    held = held_by_contact(off, c0, c1, 0.03, 0.005)
    assert np.allclose(held.axis, [0.0, 1.0, 0.0])  # the chord's line, the fitted axis's sense


def test_an_axis_along_the_chord_is_left_alone():
    c0, c1 = np.zeros(3), np.array([0.2, 0.0, 0.0])
    along = Screw(REVOLUTE, np.array([1.0, 0.0, 0.0]), np.zeros(3), 1.0)
    assert held_by_contact(along, c0, c1, 0.03, 0.005) is along
