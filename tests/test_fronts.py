"""One front per free-standing object (pipeline/fronts.py), on hand-made scans."""

import numpy as np

from houseditto.pipeline.fronts import FrontConfig, object_groups, one_front_per_object
from houseditto.pipeline.hotspots import Hotspot


def _box_surface(lo, hi, step=0.02) -> np.ndarray:
    """Points on the faces of the box [lo, hi] (3,) m, ``step`` apart."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    axes = [np.arange(lo[k], hi[k] + 1e-9, step) for k in range(3)]
    faces = []
    for k in range(3):
        u, v = [a for j, a in enumerate(axes) if j != k]
        uu, vv = np.meshgrid(u, v, indexing="ij")
        for side in (lo[k], hi[k]):
            f = np.empty((uu.size, 3))
            f[:, k] = side
            f[:, [j for j in range(3) if j != k]] = np.c_[uu.ravel(), vv.ravel()]
            faces.append(f)
    return np.vstack(faces)


def _floor(half=3.0, step=0.02) -> np.ndarray:
    g = np.arange(-half, half, step)
    xx, yy = np.meshgrid(g, g)
    return np.c_[xx.ravel(), yy.ravel(), np.zeros(xx.size)]


def _hotspot(point, normal, score) -> Hotspot:
    return Hotspot(np.asarray(point, float), np.asarray(normal, float), score, 0)


def test_the_back_and_sides_of_a_free_standing_cabinet_are_dropped_its_front_and_lid_kept():
    # a cabinet 0.8 x 0.5 x 0.9 m on the floor, its front facing -y; a second, 1 m away, facing +x
    scan = np.vstack([_floor(), _box_surface([0.0, 0.0, 0.0], [0.8, 0.5, 0.9]),
                      _box_surface([1.8, 0.0, 0.0], [2.3, 0.8, 0.9])])
    front = [_hotspot([0.2, 0.0, 0.6], [0, -1, 0], 0.95), _hotspot([0.6, 0.0, 0.3], [0.05, -1, 0], 0.7)]
    back = _hotspot([0.4, 0.5, 0.5], [0, 1, 0], 0.88)
    side = _hotspot([0.8, 0.25, 0.5], [1, 0, 0], 0.8)
    lid = _hotspot([0.4, 0.25, 0.9], [0.1, 0.0, 1.0], 0.6)
    other = [_hotspot([2.3, 0.4, 0.5], [1, 0, 0], 0.85), _hotspot([2.0, 0.0, 0.5], [0, -1, 0], 0.6)]
    hotspots = [front[0], back, other[0], side, front[1], lid, other[1]]
    kept = one_front_per_object(scan, hotspots, FrontConfig())
    assert kept == [front[0], other[0], front[1], lid]  # the order kept; each object's own front
    assert one_front_per_object(scan, hotspots, FrontConfig(enabled=False)) == hotspots
    # a back scored within min_lead (0.05) of the front: the verifier cannot tell them apart, and the
    # first cabinet keeps every hotspot; the second still loses its side
    close = _hotspot([0.4, 0.5, 0.5], [0, 1, 0], 0.93)
    hotspots = [front[0], close, other[0], side, front[1], lid, other[1]]
    assert one_front_per_object(scan, hotspots, FrontConfig()) == [front[0], close, other[0], side, front[1], lid]
    assert one_front_per_object(scan, hotspots, FrontConfig(min_lead=0.0)) == [front[0], other[0], front[1], lid]


def test_a_cabinet_joined_to_a_wall_keeps_every_hotspot():
    wall = _box_surface([-1.0, 0.52, 0.0], [2.0, 0.62, 2.6])  # touching the cabinet's back, 2.6 m tall
    scan = np.vstack([_floor(), _box_surface([0.0, 0.0, 0.0], [0.8, 0.5, 0.9]), wall])
    free = object_groups(scan, FrontConfig()).free
    assert len(free) == 1 and not free[0]  # one group, the wall's
    hotspots = [_hotspot([0.2, 0.0, 0.6], [0, -1, 0], 0.95), _hotspot([0.8, 0.25, 0.5], [1, 0, 0], 0.8)]
    assert one_front_per_object(scan, hotspots, FrontConfig()) == hotspots
