"""Two misread hinges and what corrects them (pipeline/geometric): a door grasped at its middle and
swung 100° fits as well turned 80° about a line in front of it, redone flipped because a hinge is
fixed to its part (``GeometryConfig.hinge_reach_m``); a fit tilted far off, held to the contact's
chord, keeps a wrong line until it is refit from the held joint (``contact_refit_deg``)."""

from dataclasses import replace

import numpy as np
from scipy.spatial.transform import Rotation

from houseditto.conventions import closest_point_on_line
from houseditto.geometry import IcpResult, screw_from_motion
from houseditto.pipeline.geometric import GeometryConfig
from houseditto.pipeline.geometric.acceptance import _held, _screw
from houseditto.pipeline.geometric.fit import fit_moving_part

HINGE = np.array([0.0, -0.01, 0.0])  # the door's hinge line: vertical, at its left edge
SWING = np.deg2rad(-100.0)  # about +z: the door's free edge comes out towards -y


def _grid(xs, zs, y):
    x, z = np.meshgrid(xs, zs)
    return np.stack([x.ravel(), np.full(x.size, y), z.ravel()], axis=1)


def _door_scene(contact_x=0.175):
    """Before / after clouds (m): a door front 0.33 m wide (one face seen, 1 cm spacing) on a carcass
    whose side and top faces stay put, and the contact ``contact_x`` from the hinge (default: at the
    door's middle) before and after."""
    rng = np.random.default_rng(0)
    door = _grid(np.arange(0.01, 0.34, 0.01), np.arange(0.02, 0.30, 0.01), -0.01)
    side = np.array([[x, y, z] for x in (-0.005, 0.345) for y in np.arange(0.0, 0.3, 0.01)
                     for z in np.arange(0.0, 0.31, 0.01)])
    top = np.array([[x, y, 0.315] for x in np.arange(0.0, 0.35, 0.01) for y in np.arange(0.0, 0.3, 0.01)])
    static = np.concatenate([side, top])
    r = Rotation.from_rotvec([0.0, 0.0, SWING]).as_matrix()
    opened = (door - HINGE) @ r.T + HINGE
    c0 = np.array([contact_x, -0.01, 0.16])
    c1 = r @ (c0 - HINGE) + HINGE
    jitter = lambda p: p + rng.normal(0.0, 0.001, p.shape)  # noqa: E731
    b, a = jitter(np.concatenate([door, static])), jitter(np.concatenate([opened, static]))
    mask = np.zeros(len(b), bool)
    mask[:len(door)] = True
    return b, a, mask, c0, c1


def _hinge_error_m(fit, b, mask):
    centre = b[mask].mean(axis=0)
    screw = screw_from_motion(fit.rotation, fit.translation, centre)
    foot = closest_point_on_line(centre, screw.pivot, screw.axis)
    true_foot = HINGE + np.array([0.0, 0.0, centre[2]])
    return float(np.linalg.norm(foot - true_foot)), float(np.degrees(screw.state))


def test_a_door_grasped_at_its_middle_hinges_at_its_edge():
    b, a, mask, c0, c1 = _door_scene()
    cfg = GeometryConfig()
    fit, _, _ = fit_moving_part(b, a, c0, c1, [(mask, mask, ())], cfg)
    error_m, angle_deg = _hinge_error_m(fit, b, mask)
    assert error_m < 0.02 and abs(angle_deg - 100.0) < 3.0
    flipped, _, _ = fit_moving_part(b, a, c0, c1, [(mask, mask, ())], replace(cfg, hinge_reach_m=None))
    error_m, angle_deg = _hinge_error_m(flipped, b, mask)
    assert error_m > 0.1 and abs(angle_deg - 80.0) < 3.0  # the misreading the prior corrects


def test_a_hinge_fitted_far_off_is_refit_from_the_joint_the_contact_holds():
    """A fit 20° off along the chord and 60° for 100°: the contact sets the axis upright but leaves
    the line 18 cm off; refit from the held joint, the line is the door's hinge."""
    b, a, mask, c0, c1 = _door_scene(contact_x=0.3)
    chord = (c1 - c0) / np.linalg.norm(c1 - c0)
    axis = np.cos(np.deg2rad(20.0)) * np.array([0.0, 0.0, 1.0]) + np.sin(np.deg2rad(20.0)) * chord
    r = Rotation.from_rotvec(axis * np.deg2rad(-60.0)).as_matrix()
    wrong = IcpResult(r, c1 - r @ c0, 0.004, 1.0, 10)
    cfg = GeometryConfig()
    errors = []
    for refit_deg in (None, cfg.contact_refit_deg):
        c = replace(cfg, contact_refit_deg=refit_deg)
        *_, held = _held(wrong, mask, mask, _screw(wrong, b, mask, c0, c), b, a, c0, c1, c, None, None)
        foot = closest_point_on_line(b[mask].mean(axis=0), held.pivot, held.axis)
        errors.append(float(np.linalg.norm(foot[:2] - HINGE[:2])))
        assert np.degrees(np.arccos(abs(held.axis[2]))) < 0.5
    assert errors[0] > 0.1 and errors[1] < 0.01
