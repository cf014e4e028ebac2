"""Hand-computed values for the conventions every stage relies on."""

from __future__ import annotations

import numpy as np
import pytest

from houseditto.conventions import (
    axis_angle_error,
    axis_position_error_at_part,
    line_line_distance,
    matrix_to_quat,
    point_line_distance,
    quat_to_matrix,
    unit,
    yaw_to_quat,
)


def test_axis_angle_error_is_sign_invariant():
    assert axis_angle_error([0, 0, 1], [0, 0, -1]) == pytest.approx(0.0, abs=1e-9)
    assert np.rad2deg(axis_angle_error([1, 0, 0], [1, 1, 0])) == pytest.approx(45.0)
    assert np.rad2deg(axis_angle_error([1, 0, 0], [-1, 1, 0])) == pytest.approx(45.0)
    assert np.rad2deg(axis_angle_error([1, 0, 0], [0, 3, 0])) == pytest.approx(90.0)


def test_line_distances():
    # skew lines: x-axis and a line parallel to y through (0, 0, 2): distance 2
    assert line_line_distance([0, 0, 0], [1, 0, 0], [5, 0, 2], [0, 1, 0]) == pytest.approx(2.0)
    # parallel lines 0.3 apart
    assert line_line_distance([0, 0, 0], [0, 0, 1], [0.3, 0, 7], [0, 0, -1]) == pytest.approx(0.3)
    assert point_line_distance([1, 2, 3], [0, 0, 0], [0, 0, 1]) == pytest.approx(np.sqrt(5))


def test_position_error_at_part_sees_what_line_distance_hides():
    # the predicted hinge crosses the true one at z = 10 m, 1 degree off: line distance 0,
    # but at the part (z ~ 0.5) it is ~ 9.5 m * tan(1°) = 0.166 m away
    true_p, true_u = np.array([0.0, 0.0, 0.0]), np.array([0.0, 0.0, 1.0])
    tilt = np.deg2rad(1.0)
    pred_u = np.array([np.sin(tilt), 0.0, np.cos(tilt)])
    pred_p = np.array([0.0, 0.0, 10.0])
    assert line_line_distance(true_p, true_u, pred_p, pred_u) == pytest.approx(0.0, abs=1e-9)
    err = axis_position_error_at_part([0.3, 0.0, 0.5], true_p, true_u, pred_p, pred_u)
    assert err == pytest.approx(9.5 * np.sin(tilt), rel=1e-3)


def test_quaternion_order_is_xyzw():
    q = yaw_to_quat(np.pi / 2)
    np.testing.assert_allclose(q, [0, 0, np.sqrt(0.5), np.sqrt(0.5)])
    np.testing.assert_allclose(quat_to_matrix(q) @ [1, 0, 0], [0, 1, 0], atol=1e-12)
    np.testing.assert_allclose(matrix_to_quat(quat_to_matrix(q)), q, atol=1e-12)


def test_unit_rejects_zero_and_nan():
    with pytest.raises(ValueError):
        unit([0, 0, 0])
    with pytest.raises(ValueError):
        unit([np.nan, 0, 1])
