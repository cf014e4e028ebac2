"""The gripper contact's chord and path as constraints on a fitted joint (pipeline/geometric/contact.py)."""

import numpy as np
from scipy.spatial.transform import Rotation

from houseditto.conventions import PRISMATIC, REVOLUTE, axis_angle_error, closest_point_on_line
from houseditto.geometry import Screw
from houseditto.pipeline.geometric.contact import arc_of, contact_violation_m, held_by_contact, refuted_hinge

HINGE = np.array([0.0, 0.0, 1.0])
PIVOT = np.array([1.0, 2.0, 0.5])


def _door_contacts(angle_deg=60.0, radius=0.4):
    """A contact on a door hinged about the vertical line through PIVOT, before and after it opened."""
    path = _door_path(angle_deg, radius)
    return path[0], path[-1]


def _door_path(angle_deg=60.0, radius=0.4, samples=17):
    """The contact's path (samples, 3) as the door of :func:`_door_contacts` opens."""
    c0 = PIVOT + np.array([radius, 0.0, 0.3])
    turns = Rotation.from_rotvec(np.outer(np.linspace(0.0, np.deg2rad(angle_deg), samples), HINGE)).as_matrix()
    return PIVOT + (turns @ (c0 - PIVOT))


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


def _hinge_error(screw):
    """Axis error (deg) and distance (m) of the screw's line from the true hinge at the contact's height."""
    foot = closest_point_on_line(PIVOT + np.array([0.0, 0.0, 0.3]), screw.pivot, screw.axis)
    return np.rad2deg(axis_angle_error(screw.axis, HINGE)), np.linalg.norm((foot - PIVOT)[:2])


def test_the_path_sets_upright_a_hinge_the_chord_leaves_tilted():
    # a door opened square in one pull: the fit tilted 20° within the plane normal to the chord
    path = _door_path(97.0)
    c0, c1 = path[0], path[-1]
    chord = (c1 - c0) / np.linalg.norm(c1 - c0)
    sideways = np.cross(HINGE, chord)
    tilted = Screw(REVOLUTE, _tilted(HINGE, sideways, 20.0), PIVOT, np.deg2rad(97))
    assert contact_violation_m(tilted, c0, c1) < 1e-9  # the chord sees nothing wrong
    assert held_by_contact(tilted, c0, c1, 0.03, 0.005) is tilted
    arc = arc_of(path[1:-1], c0, c1, 0.02, 0.005)
    held = held_by_contact(tilted, c0, c1, 0.03, 0.005, arc)
    deg, off_m = _hinge_error(held)
    assert deg < 1e-6 and off_m < 1e-9
    assert np.dot(held.axis, tilted.axis) > 0 and held.state == tilted.state


def test_a_slide_whose_contact_swept_an_arc_is_the_arcs_hinge():
    path = _door_path(60.0)
    c0, c1 = path[0], path[-1]
    misread = Screw(PRISMATIC, (c1 - c0) / np.linalg.norm(c1 - c0), c0, float(np.linalg.norm(c1 - c0)))
    hinge = held_by_contact(misread, c0, c1, 0.03, 0.005, arc_of(path, c0, c1, 0.02, 0.005))
    deg, off_m = _hinge_error(hinge)
    assert hinge.joint_type == REVOLUTE and deg < 1e-6 and off_m < 1e-9
    assert abs(np.rad2deg(hinge.state) - 60.0) < 1e-6
    # the turn is positive about its axis: the contact's start turned by the state lands on its end
    turn = Rotation.from_rotvec(hinge.axis * hinge.state).as_matrix()
    assert np.allclose(hinge.pivot + turn @ (c0 - hinge.pivot), c1)


def test_a_path_too_straight_or_not_a_turn_says_nothing():
    short = _door_path(15.0)  # bows 3 mm from its chord at 0.4 m
    assert arc_of(short, short[0], short[-1], 0.02, 0.005) is None
    line = np.linspace([0.0, 0.0, 0.5], [0.0, -0.3, 0.5], 17)
    assert arc_of(line, line[0], line[-1], 0.02, 0.005) is None
    kinked = line + np.outer(np.abs(np.linspace(-1.0, 1.0, 17)) < 0.5, [0.05, 0.0, 0.0])  # a step, not a circle
    assert arc_of(kinked, kinked[0], kinked[-1], 0.02, 0.005) is None
    path = _door_path(60.0)
    assert arc_of(path, path[0], path[-1], 0.02, 0.005) is not None


def test_a_hinge_fit_stands_within_the_hands_noise_about_its_arc():
    path = _door_path(97.0)
    c0, c1 = path[0], path[-1]
    sideways = np.cross(HINGE, (c1 - c0) / np.linalg.norm(c1 - c0))
    fit = Screw(REVOLUTE, _tilted(HINGE, sideways, 1.0), PIVOT, np.deg2rad(97))
    exact = arc_of(path, c0, c1, 0.02, 0.005)
    assert exact.scatter_m < 1e-9
    # the exact hand: a fit 1° off spreads its path ~5 mm along its axis, past a 1 mm floor; 1 mm over
    # the path's 13.5 cm bow tilts the arc by 0.42°, well within what an arc may tilt to hold a fit
    assert 0.13 < exact.bow_m < 0.14 and abs(np.rad2deg(exact.tilt_rad(0.001, 3.0)) - 0.42) < 0.01
    assert np.rad2deg(axis_angle_error(held_by_contact(fit, c0, c1, 0.03, 0.005, exact, 0.001, 3.0,
                                                       np.deg2rad(2.0)).axis, HINGE)) < 1e-6
    # a hand scattered ~2.5 mm about its arc: the same fit agrees with it within 3x that, and stands
    wobble = np.random.default_rng(0).normal(0.0, 0.0025, path.shape)
    wobble[[0, -1]] = 0.0
    noisy = arc_of(path + wobble, c0, c1, 0.02, 0.01)
    assert 0.0015 < noisy.scatter_m < 0.004
    assert held_by_contact(fit, c0, c1, 0.03, 0.01, noisy, 0.001, 3.0) is fit


def test_an_arc_that_bows_little_does_not_tilt_a_good_fit():
    # a fridge door turned 31° at 0.55 m bows 2.0 cm; a hand 1 mm off the path's plane at its middle
    # tilts the arc ~2.7°, while the fit is 0.5° off: the arc is trusted for the type, not the axis
    path = _door_path(31.0, 0.55)
    c0, c1 = path[0], path[-1]
    chord = (c1 - c0) / np.linalg.norm(c1 - c0)
    bent = path + np.outer(np.sin(np.linspace(0.0, np.pi, len(path))), 0.001 * HINGE)
    arc = arc_of(bent, c0, c1, 0.02, 0.005)
    assert arc is not None and 0.02 < arc.bow_m < 0.021 and np.rad2deg(arc.tilt_rad(0.001, 3.0)) > 2.8
    assert np.rad2deg(axis_angle_error(arc.normal, HINGE)) > 2.0
    fit = Screw(REVOLUTE, _tilted(HINGE, chord, 0.5), PIVOT, np.deg2rad(31))  # spreads the path 2.5 mm
    assert contact_violation_m(fit, c0, c1) < 0.005  # within the chord's tolerance
    assert held_by_contact(fit, c0, c1, 0.03, 0.005, arc, 0.001, 3.0, np.deg2rad(2.0)) is fit
    # with no limit on the arc's tilt, it would have tilted the fit
    assert np.rad2deg(axis_angle_error(held_by_contact(fit, c0, c1, 0.03, 0.005, arc, 0.001, 3.0).axis,
                                       HINGE)) > 2.0
    # a slide still becomes its hinge: the arc says what kind of joint it is
    slide = Screw(PRISMATIC, chord, c0, float(np.linalg.norm(c1 - c0)))
    assert held_by_contact(slide, c0, c1, 0.03, 0.005, arc, 0.001, 3.0, np.deg2rad(2.0)).joint_type == REVOLUTE


def test_a_straight_path_refutes_a_hinge_that_would_have_bowed_it():
    # a drawer pulled 30 cm straight, fitted as a 17° turn about a line 1 m away: that turn bows the
    # contact 1.1 cm from its chord, the hand kept within 1 mm of it
    c0, c1 = np.array([0.0, 0.0, 0.5]), np.array([0.0, -0.3, 0.5])
    line = np.linspace(c0, c1, 17) + np.outer(np.sin(np.linspace(0.0, np.pi, 17)), [0.001, 0.0, 0.0])
    hinge = Screw(REVOLUTE, HINGE, np.array([-1.0, -0.15, 0.5]), np.deg2rad(17.0))
    assert refuted_hinge(hinge, line, c0, c1, 0.005)
    slide = held_by_contact(hinge, c0, c1, 0.03, 0.005, path=line)
    assert slide.joint_type == PRISMATIC and np.rad2deg(axis_angle_error(slide.axis, c1 - c0)) < 1e-6
    assert abs(slide.state - 0.3) < 1e-9
    # a small turn (a 15° door at 0.4 m bows 3 mm) is not refuted by its own path, nor a hinge by a
    # path that bowed as it predicts
    door = _door_path(15.0)
    small = Screw(REVOLUTE, HINGE, PIVOT, np.deg2rad(15.0))
    assert not refuted_hinge(small, door, door[0], door[-1], 0.005)
    assert held_by_contact(small, door[0], door[-1], 0.03, 0.005, path=door) is small
    wide = _door_path(60.0)
    assert not refuted_hinge(Screw(REVOLUTE, HINGE, PIVOT, np.deg2rad(60.0)), wide, wide[0], wide[-1], 0.005)
