"""Triangle meshes for the validation source and a small OBJ writer (no third-party mesh library).

Every mesh is a pair of arrays: ``vertices`` (V, 3) float64 metres and ``faces`` (F, 3) int, counter-
clockwise seen from outside (outward normals). Shapes are built closed and convex piece by piece
(chamfered boxes, extruded convex profiles), so a piece's box hull is a faithful collision shape.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

OBJ_DECIMALS = 5
"""Digits after the decimal point in written OBJ coordinates (10 µm)."""


@dataclass(frozen=True)
class Mesh:
    """``vertices`` (V, 3) float64, metres, in whatever frame the owner states; ``faces`` (F, 3) int."""

    vertices: np.ndarray
    faces: np.ndarray

    def transformed(self, rotation: np.ndarray, translation) -> Mesh:
        """A new mesh with every vertex mapped to ``rotation @ v + translation``."""
        v = self.vertices @ np.asarray(rotation, dtype=np.float64).T + np.asarray(translation, dtype=np.float64)
        return Mesh(v, self.faces.copy())

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """(min, max) (3,) corners of the vertices."""
        return self.vertices.min(axis=0), self.vertices.max(axis=0)


def merge(meshes: list[Mesh]) -> Mesh:
    """One mesh holding all of ``meshes`` (their frames must agree)."""
    verts, faces, base = [], [], 0
    for m in meshes:
        verts.append(m.vertices)
        faces.append(m.faces + base)
        base += len(m.vertices)
    return Mesh(np.concatenate(verts), np.concatenate(faces))


def _convex_hull_faces(points: np.ndarray, polygons: list[list[int]]) -> np.ndarray:
    """Fan-triangulate convex ``polygons`` (vertex index lists) and orient each triangle outward
    (away from the centroid of ``points``: valid because the solid is convex)."""
    centre = points.mean(axis=0)
    tris = []
    for poly in polygons:
        for k in range(1, len(poly) - 1):
            a, b, c = poly[0], poly[k], poly[k + 1]
            n = np.cross(points[b] - points[a], points[c] - points[a])
            if np.linalg.norm(n) < 1e-12:
                continue
            tris.append((a, b, c) if n @ (points[a] - centre) > 0 else (a, c, b))
    return np.asarray(tris, dtype=np.int64)


def chamfered_box(size, centre=(0.0, 0.0, 0.0), bevel: float = 0.003) -> Mesh:
    """A box of edge lengths ``size`` (3,) m centred at ``centre`` with every edge and corner cut
    by ``bevel`` m (clamped to a third of the smallest half-size): 24 vertices, 44 triangles."""
    half = np.asarray(size, dtype=np.float64) / 2.0
    b = float(min(bevel, half.min() / 3.0))
    signs = [(sx, sy, sz) for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]
    pts, index = [], {}
    for s in signs:
        for k in range(3):
            p = np.asarray(s) * (half - b)
            p[k] = s[k] * half[k]
            index[(s, k)] = len(pts)
            pts.append(p)
    pts = np.asarray(pts)
    polys = []
    for k in range(3):  # the six faces, each from the four corners on its side
        i, j = [a for a in range(3) if a != k]
        for sk in (-1, 1):
            ring = []
            for si, sj in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
                s = [0, 0, 0]
                s[k], s[i], s[j] = sk, si, sj
                ring.append(index[(tuple(s), k)])
            polys.append(ring)
    for k in range(3):  # the twelve edge bevels along axis k
        i, j = [a for a in range(3) if a != k]
        for si in (-1, 1):
            for sj in (-1, 1):
                quad = []
                for sk, m in ((-1, i), (-1, j), (1, j), (1, i)):
                    s = [0, 0, 0]
                    s[k], s[i], s[j] = sk, si, sj
                    quad.append(index[(tuple(s), m)])
                polys.append(quad)
    polys += [[index[(s, 0)], index[(s, 1)], index[(s, 2)]] for s in signs]  # corner facets
    return Mesh(pts + np.asarray(centre, dtype=np.float64), _convex_hull_faces(pts, polys))


def rounded_profile(width: float, height: float, radius: float, segments: int = 4) -> np.ndarray:
    """(K, 2) convex outline of a ``width`` × ``height`` rectangle centred at 0 with corners rounded by
    ``radius`` (m), counter-clockwise."""
    r = float(min(radius, width / 2.0 - 1e-4, height / 2.0 - 1e-4))
    out = []
    for cx, cy, a0 in ((1, 1, 0.0), (-1, 1, 0.5), (-1, -1, 1.0), (1, -1, 1.5)):
        for t in np.linspace(0.0, 0.5, segments + 1):
            a = np.pi * (a0 + t)
            out.append((cx * (width / 2.0 - r) + r * np.cos(a), cy * (height / 2.0 - r) + r * np.sin(a)))
    return np.asarray(out)


def circle_profile(radius: float, segments: int = 12) -> np.ndarray:
    """(segments, 2) regular polygon of circumradius ``radius`` (m), counter-clockwise."""
    a = np.arange(segments) * 2.0 * np.pi / segments
    return np.stack([radius * np.cos(a), radius * np.sin(a)], axis=1)


def extrusion(profile: np.ndarray, length: float, axis: int, centre=(0.0, 0.0, 0.0)) -> Mesh:
    """A prism: the convex 2-D ``profile`` (K, 2) m swept ``length`` m along coordinate ``axis``
    (0 x, 1 y, 2 z), centred at ``centre``. The profile's two coordinates are the other two axes in
    cyclic order (for axis 1: z, x)."""
    k = len(profile)
    u, v = (axis + 1) % 3, (axis + 2) % 3
    pts = np.zeros((2 * k, 3))
    for end in (0, 1):
        pts[end * k:(end + 1) * k, u] = profile[:, 0]
        pts[end * k:(end + 1) * k, v] = profile[:, 1]
        pts[end * k:(end + 1) * k, axis] = (end - 0.5) * length
    polys = [list(range(k)), list(range(k, 2 * k))]
    polys += [[a, (a + 1) % k, k + (a + 1) % k, k + a] for a in range(k)]
    return Mesh(pts + np.asarray(centre, dtype=np.float64), _convex_hull_faces(pts, polys))


def obj_text(mesh: Mesh, comment: str = "") -> str:
    """Wavefront OBJ text: vertices, one flat normal per face, faces ``v//vn`` (1-based)."""
    v, f = mesh.vertices, mesh.faces
    n = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-12)
    fmt = f"{{:.{OBJ_DECIMALS}f}}"
    lines = [f"# {comment}"] if comment else []
    lines += ["v " + " ".join(fmt.format(x + 0.0) for x in p) for p in v]
    lines += ["vn " + " ".join(f"{x + 0.0:.4f}" for x in q) for q in n]
    lines += [f"f {a + 1}//{i + 1} {b + 1}//{i + 1} {c + 1}//{i + 1}" for i, (a, b, c) in enumerate(f)]
    return "\n".join(lines) + "\n"
