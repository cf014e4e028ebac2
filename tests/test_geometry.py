"""Kabsch, ICP and screw extraction on synthetic motions with known answers."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from houseditto.conventions import PRISMATIC, REVOLUTE, axis_angle_error, point_line_distance
from houseditto.geometry import estimate_normals, icp, icp_starts, kabsch, nn_tree, screw_from_motion


def _slab(rng, n=3000):
    """Points on the faces of a 0.6 × 0.02 × 0.8 m door slab plus a handle (not symmetric)."""
    pts = rng.uniform([-0.01, 0, 0], [0.01, 0.6, 0.8], (n, 3))
    face = rng.integers(0, 3, n)
    pts[face == 0, 0] = 0.01
    pts[face == 1, 1] = rng.choice([0.0, 0.6], (face == 1).sum())
    handle = rng.uniform([0.01, 0.5, 0.3], [0.04, 0.52, 0.5], (200, 3))
    return np.concatenate([pts, handle])


def test_kabsch_recovers_exact_motion():
    rng = np.random.default_rng(0)
    src = rng.normal(size=(50, 3))
    r = Rotation.from_rotvec([0.3, -0.2, 0.5]).as_matrix()
    t = np.array([0.1, 2.0, -0.5])
    r_est, t_est = kabsch(src, src @ r.T + t)
    np.testing.assert_allclose(r_est, r, atol=1e-10)
    np.testing.assert_allclose(t_est, t, atol=1e-10)


def test_batched_kabsch_is_each_rows_kabsch():
    rng = np.random.default_rng(3)
    src, dst, w = rng.normal(size=(4, 30, 3)), rng.normal(size=(4, 30, 3)), rng.uniform(0.1, 1, (4, 30))
    r, t = kabsch(src, dst, w)
    for i in range(4):
        r_i, t_i = kabsch(src[i], dst[i], w[i])
        np.testing.assert_allclose(r[i], r_i, atol=1e-12)
        np.testing.assert_allclose(t[i], t_i, atol=1e-12)
        assert np.linalg.det(r[i]) == pytest.approx(1.0)


def _icp_one_start(src, dst, r, t, iterations, tol_m, anchor, rotate, trim=0.2):
    """Trimmed anchored ICP from one start, written plainly (per-iteration Kabsch on the kept pairs)."""
    from scipy.spatial import cKDTree

    tree, keep_n, prev, it = cKDTree(dst), int(len(src) * (1 - trim)), np.inf, 0
    for it in range(1, iterations + 1):  # noqa: B007 - the count is compared
        dist, idx = tree.query(src @ r.T + t)
        order = np.argsort(dist)[:keep_n]
        a, b = np.vstack([src[order], anchor[0]]), np.vstack([dst[idx[order]], anchor[1]])
        w = np.append(np.ones(keep_n), anchor[2] / (1 - anchor[2]) * keep_n)
        if rotate:
            r, t = kabsch(a, b, w)
        else:
            t = (w / w.sum()) @ (b - a @ r.T)
        err = np.sqrt(np.mean(dist[order] ** 2))
        if abs(prev - err) < tol_m:
            break
        prev = err
    return r, t, it


def test_icp_from_many_starts_at_once_is_icp_from_each():
    """The batched multi-start ICP stops each start when it converges, as ICP from that start alone."""
    rng = np.random.default_rng(4)
    before, after = _slab(rng, 800), _slab(rng, 800) @ Rotation.from_rotvec([0, 0, 0.4]).as_matrix().T
    starts = [(Rotation.from_rotvec(v).as_matrix(), rng.normal(0, 0.05, 3))
              for v in ([0, 0, 0], [0, 0, 0.3], [0.2, 0, -0.5], [0, 0, 1.6])]
    anchor = (before[0], after[0], 0.1)
    for rotate in (True, False):
        batched = icp_starts(before, after, starts, iterations=40, tol_m=1e-4, anchor=anchor, rotate=rotate)
        assert len({f.iterations for f in batched}) > 1  # the starts converge at different iterations
        for (r0, t0), fit in zip(starts, batched):
            r, t, its = _icp_one_start(before, after, r0, t0, 40, 1e-4, anchor, rotate)
            assert fit.iterations == its
            np.testing.assert_allclose(fit.rotation, r, atol=1e-9)
            np.testing.assert_allclose(fit.translation, t, atol=1e-9)


def test_screw_of_a_hinge_rotation():
    pivot, axis, angle = np.array([1.0, 2.0, 0.0]), np.array([0.0, 0.0, 1.0]), np.deg2rad(30)
    r = Rotation.from_rotvec(axis * angle).as_matrix()
    t = pivot - r @ pivot
    s = screw_from_motion(r, t, centre=[1.3, 2.0, 0.4])
    assert s.joint_type == REVOLUTE
    assert np.rad2deg(axis_angle_error(s.axis, axis)) < 1e-6
    assert point_line_distance(s.pivot, pivot, axis) < 1e-9
    np.testing.assert_allclose(s.pivot, [1.0, 2.0, 0.4], atol=1e-9)  # closest to the centre
    assert s.state == pytest.approx(angle)


def test_screw_of_a_translation():
    s = screw_from_motion(np.eye(3), np.array([0.0, 0.25, 0.0]), centre=[0, 0, 0])
    assert s.joint_type == PRISMATIC
    np.testing.assert_allclose(s.axis, [0, 1, 0])
    assert s.state == pytest.approx(0.25)


def test_icp_recovers_a_door_opening_from_resampled_points():
    rng = np.random.default_rng(1)
    before, after_src = _slab(rng), _slab(rng)  # two different samplings of the same door
    r = Rotation.from_rotvec([0, 0, np.deg2rad(25)]).as_matrix()
    after = after_src @ r.T
    fit = icp(before, after, init_t=after.mean(axis=0) - before.mean(axis=0))
    s = screw_from_motion(fit.rotation, fit.translation, before.mean(axis=0))
    assert s.joint_type == REVOLUTE
    assert np.rad2deg(axis_angle_error(s.axis, [0, 0, 1])) < 1.0
    assert np.rad2deg(abs(s.state)) == pytest.approx(25.0, abs=0.5)
    assert fit.rmse_m < 0.01


def test_normals_face_the_camera():
    rng = np.random.default_rng(2)
    xyz = np.c_[rng.uniform(0, 1, 500), rng.uniform(0, 1, 500), np.zeros(500)]
    n = estimate_normals(xyz, eyes=[[0.5, 0.5, 2.0]])
    assert np.all(n[:, 2] > 0.99)


def test_normals_face_the_cameras_that_see_them_not_the_nearest():
    """A free-standing box in a ring of cameras: the face towards the ring's centre has its nearest
    camera behind the box, yet its normals point out of the box, towards the cameras that see it."""
    rng = np.random.default_rng(3)
    lo, hi = np.array([1.2, -0.3, 0.0]), np.array([1.8, 0.3, 0.8])
    faces = []
    for axis in range(3):
        for side in (lo, hi):
            if axis == 2 and side is lo:
                continue  # the bottom rests on the floor
            pts = rng.uniform(lo, hi, (600, 3))
            pts[:, axis] = side[axis]
            faces.append(pts)
    xyz = np.concatenate(faces)
    ring = np.arange(8) * np.pi / 4
    eyes = np.c_[3.0 * np.cos(ring), 3.0 * np.sin(ring), np.full(8, 1.5)]
    n = estimate_normals(xyz, eyes)
    inner = faces[0]  # the x = 1.2 face, towards the ring's centre; its nearest camera is at x = 3
    assert np.linalg.norm(eyes - inner.mean(axis=0), axis=1).argmin() == 0
    assert np.mean(n[:600, 0] < 0) > 0.97
    centre = (lo + hi) / 2
    assert np.mean(np.einsum("ni,ni->n", n, xyz - centre) > 0) > 0.95  # every face: out of the box


def test_nn_tree_answers_as_scipys_default_tree():
    """pykdtree's search and the ball queries' layout change how the answer is found, never the
    answer: on a scan-like cloud (a dense slab, duplicated points) queried from on and far off its
    surface, the nearest distances and indices, the k nearest distances, the bounded queries' misses,
    every ball and every pair are SciPy's default tree's, and the nearest point is SciPy's (of two
    copies of a point, either); so are a single point's scalars, a batch (S, M, 3)'s shape, a short
    neighbour list's padding and an empty cloud's answers."""
    from scipy.spatial import cKDTree

    rng = np.random.default_rng(3)
    slab = np.column_stack([rng.uniform(0, 1, 6000), rng.uniform(0, 0.5, 6000), rng.normal(0, 0.002, 6000)])
    cloud = np.concatenate([slab, slab[:500]])  # duplicates, as fused views leave them
    queries = np.concatenate([slab[::7] + rng.normal(0, 0.01, (len(slab[::7]), 3)),
                              rng.uniform(-1, 2, (500, 3))])
    ours, ref = nn_tree(cloud), cKDTree(cloud)
    (d, i), (d_ref, i_ref) = ours.query(queries), ref.query(queries)
    np.testing.assert_array_equal(d, d_ref)
    np.testing.assert_array_equal(cloud[i], cloud[i_ref])  # a duplicated point: either copy
    assert np.mean(i == i_ref) > 0.9 and np.all((i == i_ref) | (i_ref < 500) | (i_ref >= 6000))
    for k in (1, 8):
        np.testing.assert_array_equal(ours.query(queries, k=k)[0], ref.query(queries, k=k)[0])
    bounded = {"distance_upper_bound": 0.05}
    (d, i), (d_ref, i_ref) = ours.query(queries, **bounded), ref.query(queries, **bounded)
    np.testing.assert_array_equal(d, d_ref)
    np.testing.assert_array_equal(np.isinf(d), i == len(cloud))
    for q in queries[::97]:
        assert sorted(ours.query_ball_point(q, 0.1)) == sorted(ref.query_ball_point(q, 0.1))
    assert ours.query_pairs(0.004) == ref.query_pairs(0.004)  # sets of (i, j), i < j
    one = ours.query(queries[0])
    assert np.ndim(one[0]) == 0 and one == ref.query(queries[0])
    assert ours.query(queries[:12].reshape(3, 4, 3))[0].shape == (3, 4)
    few = cloud[:5]
    for got, want in zip(nn_tree(few).query(queries[:9], k=8), cKDTree(few).query(queries[:9], k=8)):
        np.testing.assert_array_equal(got, want)  # three missing neighbours each: inf, index 5
    for got, want in zip(nn_tree(cloud[:0]).query(queries[:4]), cKDTree(cloud[:0]).query(queries[:4])):
        np.testing.assert_array_equal(got, want)


def test_nn_tree_searches_on_one_openmp_thread():
    """pykdtree's OpenMP runtime runs one thread whatever ``OMP_NUM_THREADS`` says, and the variable is
    left as it was (torch's runtime reads it): checked in a fresh interpreter told to use 2 threads."""
    import os
    import subprocess
    import sys

    code = ("import numpy as np, os, threadpoolctl\n"
            "from houseditto.geometry import nn_tree\n"
            "nn_tree(np.ones((4, 3))).query(np.zeros((2, 3)))\n"
            "libs = [i for i in threadpoolctl.threadpool_info() if 'pykdtree' in i['filepath']]\n"
            "print(len(libs), libs[0]['num_threads'], os.environ['OMP_NUM_THREADS'])\n")
    out = subprocess.run([sys.executable, "-c", code], env=os.environ | {"OMP_NUM_THREADS": "2"},
                         capture_output=True, text=True, check=True).stdout.split()
    assert out == ["1", "1", "2"]


def test_nn_tree_without_pykdtree_answers_from_scipy_with_one_warning():
    """Where pykdtree cannot load (a platform whose wheel wants an OpenMP library it lacks), every
    query goes to SciPy's tree — the same answers — and the log says so once: checked in a fresh
    interpreter in which importing pykdtree fails."""
    import subprocess
    import sys

    code = ("import sys, logging, numpy as np\n"
            "sys.modules['pykdtree'] = None\n"  # importing it now raises ImportError
            "logging.basicConfig(level=logging.WARNING, format='%(message)s')\n"
            "from scipy.spatial import cKDTree\n"
            "from houseditto.geometry import nn_tree\n"
            "rng = np.random.default_rng(0); cloud, q = rng.uniform(0, 1, (500, 3)), rng.uniform(-1, 2, (50, 3))\n"
            "for _ in range(2):\n"
            "    got = nn_tree(cloud).query(q, distance_upper_bound=0.3)\n"
            "    want = cKDTree(cloud).query(q, distance_upper_bound=0.3)\n"
            "    assert all(np.array_equal(a, b) for a, b in zip(got, want))\n"
            "print('ok')\n")
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert run.stdout.split() == ["ok"]
    assert run.stderr.count("pykdtree could not be loaded") == 1, run.stderr
