"""Free-space reasoning: what a fused cloud's cameras saw empty, against hand-built cases."""

from __future__ import annotations

import numpy as np

from houseditto.pipeline.geometric import GeometryConfig, SeenSpace, footprint_masks


def _wall(x: float = 1.0, half: float = 0.5, step: float = 0.01) -> np.ndarray:
    """A square wall of points in the plane x = ``x`` (metres), ``step`` apart."""
    g = np.arange(-half, half + 1e-9, step)
    yy, zz = np.meshgrid(g, g)
    return np.stack([np.full(yy.size, x), yy.ravel(), zz.ravel()], 1)


def test_a_place_in_front_of_a_seen_wall_is_empty_and_one_behind_it_is_not():
    seen = SeenSpace(_wall(), np.zeros((1, 3)), GeometryConfig(seen_bin_rad=0.012, seen_tol_m=0.03))
    pts = np.array([[0.5, 0.0, 0.0],   # between the eye and the wall: seen empty
                    [0.5, 0.2, -0.1],  # likewise, off the look axis
                    [0.98, 0.0, 0.0],  # on the wall within the tolerance: not empty
                    [1.5, 0.0, 0.0],   # behind the wall: hidden
                    [0.5, 3.0, 0.0],   # a direction no point was seen in: unknown, not empty
                    [-0.5, 0.0, 0.0]])  # behind the eye
    assert seen.seen_empty(pts).tolist() == [True, True, False, False, False, False]


def test_one_missing_point_does_not_open_a_hole_but_any_eye_that_sees_past_counts():
    wall = _wall()
    hole = np.linalg.norm(wall[:, 1:], axis=1) < 1e-9
    cfg = GeometryConfig()
    gap = SeenSpace(wall[~hole], np.zeros((1, 3)), cfg)
    assert gap.seen_empty(np.array([[0.5, 0.0, 0.0]])).all()  # the voxel gap is filled from its neighbours
    # a blocker hides the place from the first eye; a second eye beside it sees past
    blocker = _wall(0.3, half=0.05, step=0.005)
    place = np.array([[0.6, 0.0, 0.0]])
    one = SeenSpace(np.vstack([wall, blocker]), np.zeros((1, 3)), cfg)
    two = SeenSpace(np.vstack([wall, blocker]), np.array([[0.0, 0.0, 0.0], [0.0, 0.6, 0.0]]), cfg)
    assert not one.seen_empty(place).any() and two.seen_empty(place).all()


def test_footprint_grows_for_sliding_surfaces_and_shrinks_for_unexplained_points():
    """A 40 × 20 cm front sampled every 9.5 mm (with a few missing samples) as the explained core; its
    1 cm cells start 3 cells below its lowest point, so the outermost cell spans 0.39–0.40 m."""
    cfg = GeometryConfig()
    g1, g2 = np.meshgrid(np.arange(0.0, 0.4, 0.0095), np.arange(0.0, 0.2, 0.0095))
    front = np.stack([g1.ravel(), g2.ravel()], 1)
    core = np.ones(len(front), bool)
    core[::7] = False  # sampling holes the closing fills
    probes = np.array([[0.2, 0.1],     # the middle
                       [0.405, 0.1],   # just past the edge: a surface along the motion may lie there
                       [0.395, 0.1],   # the outermost cell: the carcass wall a box slides between
                       [0.37, 0.1],    # well inside
                       [0.6, 0.1]])    # elsewhere
    inside, inset = footprint_masks([front, probes], [core, np.zeros(len(probes), bool)], cfg)
    assert inside[1].tolist() == [True, True, True, True, False]
    assert inset[1].tolist() == [True, False, False, True, False]
    assert inside[0].all() and 0.7 < inset[0].mean() < 0.9  # one 1 cm rim of a 40 × 20 cm front shaved
