"""Building blocks: carcasses laid out in rows, overlay fronts (doors, flaps, drawers), sliders, lids
and handles, in the object frame of :mod:`houseditto.validation_source.model` (metres, z up, the
front faces −y, the carcass front plane at y = 0).

Fronts sit *in front of* the carcass (overlay) with a 1–3 mm gap behind them and 2–6 mm gaps between
neighbours. A side-hinged door turns about its outer front edge, so at any opening it stays in front
of its own carcass; a bottom flap about its lower front edge, a lid about its rear lower edge: every
hinge opens outward whatever the limit sign the URDF writer picks.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from houseditto.validation_source.mesh import chamfered_box, extrusion, rounded_profile
from houseditto.validation_source.model import FIXED, PRISMATIC, REVOLUTE, ObjectModel, Part, Piece

MIN_REVOLUTE_RAD = np.deg2rad(30.0)
"""Every revolute part opens at least this far (rad)."""
MIN_PRISMATIC_M = 0.15
"""Every prismatic part opens at least this far (m)."""


def slab(lo, hi, bevel: float = 0.002) -> Piece:
    """A chamfered box from its min and max corners (3,) m, object frame."""
    lo, hi = np.asarray(lo, dtype=np.float64), np.asarray(hi, dtype=np.float64)
    c, s = (lo + hi) / 2.0, hi - lo
    return Piece(chamfered_box(s, c, bevel), tuple(map(float, c)), tuple(map(float, s)))


def rounded(lo, hi, radius: float, axis: int) -> Piece:
    """A box from ``lo`` to ``hi`` (3,) m whose edges along coordinate ``axis`` are rounded by ``radius``."""
    lo, hi = np.asarray(lo, dtype=np.float64), np.asarray(hi, dtype=np.float64)
    c, s = (lo + hi) / 2.0, hi - lo
    u, v = (axis + 1) % 3, (axis + 2) % 3
    mesh = extrusion(rounded_profile(s[u], s[v], radius), s[axis], axis, c)
    return Piece(mesh, tuple(map(float, c)), tuple(map(float, s)))


def cylinder(centre, radius: float, length: float, axis: int, segments: int = 12) -> Piece:
    """A cylinder (a ``segments``-gon prism) along coordinate ``axis``; collision: its box."""
    from houseditto.validation_source.mesh import circle_profile

    size = [2.0 * radius] * 3
    size[axis] = length
    mesh = extrusion(circle_profile(radius, segments), length, axis, centre)
    return Piece(mesh, tuple(map(float, centre)), tuple(map(float, size)))


def outward_axis(line, point, centre, outward) -> tuple[float, ...]:
    """The sign of the hinge ``line`` (3,) through ``point`` that moves ``centre`` along ``outward``."""
    d = np.asarray(line, dtype=np.float64) / np.linalg.norm(line)
    if np.cross(d, np.asarray(centre) - np.asarray(point)) @ np.asarray(outward) < 0:
        d = -d
    return tuple(map(float, d))


@dataclass
class Style:
    """The look of one object: panel thickness ``t``, front thickness ``tf``, gaps (m), front style
    (plain | recessed | rounded) and handle style (bar | knob | none | grip)."""

    t: float = 0.018
    tf: float = 0.019
    back_gap: float = 0.002
    gap: float = 0.003
    front: str = "plain"
    handle: str = "bar"
    bevel: float = 0.002

    @classmethod
    def sample(cls, rng: np.random.Generator, fronts=("plain", "recessed", "rounded"),
               handles=("bar", "knob", "none", "grip")) -> Style:
        return cls(t=float(rng.uniform(0.012, 0.025)), tf=float(rng.uniform(0.014, 0.026)),
                   back_gap=float(rng.uniform(0.001, 0.003)), gap=float(rng.uniform(0.002, 0.006)),
                   front=str(rng.choice(fronts)), handle=str(rng.choice(handles)),
                   bevel=float(rng.uniform(0.001, 0.004)))


class Kit:
    """Adds carcasses and parts to ``model`` (whose ``parts[0]`` is the root ``body``)."""

    def __init__(self, model: ObjectModel, rng: np.random.Generator, style: Style):
        self.model, self.rng, self.s = model, rng, style
        self.count: dict[str, int] = {}

    @property
    def body(self) -> Part:
        return self.model.parts[0]

    def _name(self, kind: str) -> str:
        k = self.count.get(kind, 0)
        self.count[kind] = k + 1
        return f"{kind}_{k}"

    def add_body(self, *pieces: Piece) -> None:
        self.body.pieces.extend(pieces)

    # --- carcass ---------------------------------------------------------------------------------
    def box_carcass(self, x0: float, w: float, d: float, z0: float, h: float, back: bool = True,
                    yc: float = 0.0) -> None:
        """Two sides, bottom, top and back panels of a box [x0, x0+w] × [yc, yc+d] × [z0, z0+h] (m)."""
        t, b = self.s.t, self.s.bevel
        x1, z1, y1 = x0 + w, z0 + h, yc + d
        self.add_body(slab((x0, yc, z0), (x0 + t, y1, z1), b), slab((x1 - t, yc, z0), (x1, y1, z1), b),
                      slab((x0 + t, yc, z0), (x1 - t, y1, z0 + t), b),
                      slab((x0 + t, yc, z1 - t), (x1 - t, y1, z1), b))
        if back:
            self.add_body(slab((x0 + t, y1 - t, z0 + t), (x1 - t, y1, z1 - t), b))

    def rows(self, x0: float, w: float, d: float, z0: float, h: float, rows: list[tuple],
             yc: float = 0.0, door_travel: float | None = None) -> list[Part]:
        """A carcass whose front is split bottom-up into ``rows`` of (kind, height fraction, n):
        kind drawer | door | flap_down | flap_up | open; ``n`` fronts side by side (vertical dividers
        between drawers); the carcass front plane is y = ``yc``; ``door_travel`` (rad) overrides the
        side-hinged doors' drawn opening. Returns the movable parts."""
        self.box_carcass(x0, w, d, z0, h, yc=yc)
        t = self.s.t
        fr = np.array([r[1] for r in rows], dtype=np.float64)
        edges = z0 + h * np.concatenate([[0.0], np.cumsum(fr / fr.sum())])
        parts = []
        for i, (kind, _, n) in enumerate(rows):
            za, zb = float(edges[i]), float(edges[i + 1])
            if i > 0:
                self.add_body(slab((x0 + t, yc + 0.004, za - t / 2), (x0 + w - t, yc + d - t, za + t / 2),
                                   self.s.bevel))
            xs = np.linspace(x0, x0 + w, n + 1)
            for k in range(n):
                xa, xb = float(xs[k]), float(xs[k + 1])
                if kind == "drawer":
                    if k > 0:
                        self.add_body(slab((xa - t / 2, yc + 0.004, za + t / 2), (xa + t / 2, yc + d - t, zb - t / 2)))
                    cav = (xa + (t if k == 0 else t / 2), xb - (t if k == n - 1 else t / 2), za + t, zb - t)
                    parts.append(self.drawer((xa, xb, za, zb), cav, d - t, yc=yc))
                elif kind == "door":
                    hinge = ("left" if k == 0 else "right") if n == 2 else str(self.rng.choice(["left", "right"]))
                    parts.append(self.door((xa, xb, za, zb), hinge, door_travel, y0=yc - self.s.back_gap))
                elif kind in ("flap_down", "flap_up"):
                    parts.append(self.door((xa, xb, za, zb), "bottom" if kind == "flap_down" else "top",
                                           y0=yc - self.s.back_gap))
        return parts

    # --- fronts ----------------------------------------------------------------------------------
    def front_pieces(self, x0, x1, z0, z1, y0, style: str | None = None) -> list[Piece]:
        """The front panel over [x0, x1] × [z0, z1] with its back face at y = ``y0`` (front at
        ``y0 − tf``), in the object's front style; a grip style leaves a groove along the top."""
        tf, b = self.s.tf, self.s.bevel
        style = style or self.s.front
        yf = y0 - tf
        pieces = []
        if self.s.handle == "grip" and z1 - z0 > 0.12:  # recessed grip: a set-back strip along the top
            g = min(0.035, (z1 - z0) * 0.2)
            pieces.append(slab((x0, yf + tf * 0.6, z1 - g), (x1, y0, z1), b / 2))
            z1 -= g
        if style == "recessed" and min(x1 - x0, z1 - z0) > 0.2:
            r = float(min(0.07, 0.18 * min(x1 - x0, z1 - z0)))
            pieces += [slab((x0, yf, z0), (x0 + r, y0, z1), b), slab((x1 - r, yf, z0), (x1, y0, z1), b),
                       slab((x0 + r, yf, z0), (x1 - r, y0, z0 + r), b), slab((x0 + r, yf, z1 - r), (x1 - r, y0, z1), b),
                       slab((x0 + r, yf + tf * 0.45, z0 + r), (x1 - r, y0, z1 - r), b / 2)]
        elif style == "rounded":
            pieces.append(rounded((x0, yf, z0), (x1, y0, z1), min(0.012, tf * 0.45), 2))
        else:
            pieces.append(slab((x0, yf, z0), (x1, y0, z1), b))
        return pieces

    def _mass(self, x0, x1, z0, z1, density: float | None = None) -> float:
        rho = density if density is not None else float(self.rng.uniform(300.0, 900.0))
        return float(max(0.02, (x1 - x0) * (z1 - z0) * self.s.tf * rho))

    def door(self, cell, hinge: str, travel: float | None = None, y0: float | None = None) -> Part:
        """An overlay door over ``cell`` (x0, x1, z0, z1) hinged left | right (vertical axis at the
        outer front edge) | bottom | top (horizontal axis at the lower | upper front edge)."""
        g = self.s.gap / 2.0
        x0, x1, z0, z1 = cell[0] + g, cell[1] - g, cell[2] + g, cell[3] - g
        y0 = -self.s.back_gap if y0 is None else y0
        yf = y0 - self.s.tf
        pieces = self.front_pieces(x0, x1, z0, z1, y0)
        centre = ((x0 + x1) / 2, y0 - self.s.tf / 2, (z0 + z1) / 2)
        if hinge in ("left", "right"):
            point, line = (x0 if hinge == "left" else x1, yf, z0), (0.0, 0.0, 1.0)
            travel = travel or float(self.rng.uniform(np.deg2rad(92), np.deg2rad(110)))
        else:
            point, line = (x0, yf, z0 if hinge == "bottom" else z1), (1.0, 0.0, 0.0)
            travel = travel or float(self.rng.uniform(np.deg2rad(75), np.deg2rad(90)))
        axis = outward_axis(line, point, centre, (0.0, -1.0, 0.0))
        part = self.model.add(Part(self._name("door" if hinge in ("left", "right") else "flap"), pieces,
                                   self._mass(x0, x1, z0, z1), self.body.name, REVOLUTE, axis,
                                   tuple(map(float, point)), travel))
        self.handle(part, (x0, x1, z0, z1), yf, hinge)
        return part

    def drawer(self, cell, cavity, depth: float, travel: float | None = None, yc: float = 0.0) -> Part:
        """An overlay drawer front over ``cell`` with a box inside ``cavity`` (x0, x1, z0, z1) of
        ``depth`` m behind the front plane y = ``yc``, sliding out along −y."""
        s, g = self.s, self.s.gap / 2.0
        x0, x1, z0, z1 = cell[0] + g, cell[1] - g, cell[2] + g, cell[3] - g
        c = float(self.rng.uniform(0.004, 0.01))
        bx0, bx1, bz0, bz1 = cavity[0] + c, cavity[1] - c, cavity[2] + 0.004, cavity[3] - c
        bd = yc + depth - 0.015
        wall = 0.009
        y0 = yc - s.back_gap
        pieces = self.front_pieces(x0, x1, z0, z1, y0)
        pieces += [slab((bx0, y0, bz0), (bx1, bd, bz0 + wall), 0.001),
                   slab((bx0, y0, bz0 + wall), (bx0 + wall, bd, bz1), 0.001),
                   slab((bx1 - wall, y0, bz0 + wall), (bx1, bd, bz1), 0.001),
                   slab((bx0 + wall, bd - wall, bz0 + wall), (bx1 - wall, bd, bz1), 0.001)]
        inner = bd - yc
        travel = travel or float(min(0.85 * inner, max(MIN_PRISMATIC_M + 0.01, self.rng.uniform(0.6, 0.8) * inner)))
        part = self.model.add(Part(self._name("drawer"), pieces, self._mass(x0, x1, z0, z1) * 2.5,
                                   self.body.name, PRISMATIC, (0.0, -1.0, 0.0), (0.0, 0.0, 0.0), travel))
        self.handle(part, (x0, x1, z0, z1), y0 - s.tf, "drawer")
        return part

    def slider(self, cell, y0: float, direction: float, travel: float) -> Part:
        """A sliding door over ``cell`` with its back face at ``y0``, moving along ``direction`` · x."""
        x0, x1, z0, z1 = cell
        pieces = self.front_pieces(x0, x1, z0, z1, y0, "plain")
        gx = x0 + 0.03 if direction < 0 else x1 - 0.03  # a vertical finger groove near the leading edge
        pieces.append(slab((gx - 0.012, y0 - self.s.tf - 0.006, (z0 + z1) / 2 - 0.08),
                           (gx + 0.012, y0 - self.s.tf, (z0 + z1) / 2 + 0.08), 0.002))
        return self.model.add(Part(self._name("slider"), pieces, self._mass(x0, x1, z0, z1), self.body.name,
                                   PRISMATIC, (float(direction), 0.0, 0.0), (0.0, 0.0, 0.0), travel))

    def lid(self, x0, x1, y0, y1, z0, thickness: float, travel: float | None = None) -> Part:
        """A lid over [x0, x1] × [y0, y1] resting at height ``z0``, hinged along its rear lower edge."""
        pieces = [rounded((x0, y0, z0), (x1, y1, z0 + thickness), min(0.02, thickness * 0.45), 0)]
        centre = ((x0 + x1) / 2, (y0 + y1) / 2, z0 + thickness / 2)
        point = (x0, y1, z0)
        axis = outward_axis((1.0, 0.0, 0.0), point, centre, (0.0, 0.0, 1.0))
        travel = travel or float(self.rng.uniform(np.deg2rad(80), np.deg2rad(105)))
        part = self.model.add(Part(self._name("lid"), pieces, float((x1 - x0) * (y1 - y0) * thickness * 500.0),
                                   self.body.name, REVOLUTE, axis, point, travel))
        if self.s.handle in ("bar", "knob"):
            self.handle_piece(part, ((x0 + x1) / 2, y0 - 0.012, z0 + thickness / 2), "knob", vertical=False)
        return part

    # --- handles ---------------------------------------------------------------------------------
    def handle(self, front: Part, cell, yf: float, hinge: str) -> None:
        """A bar or knob (a fixed link of its own) on ``front``; none and grip add nothing here."""
        x0, x1, z0, z1 = cell
        if self.s.handle not in ("bar", "knob"):
            return
        inset = float(self.rng.uniform(0.035, 0.06))
        if hinge == "left":
            at, vertical = (x1 - inset, yf, (z0 + z1) / 2), True
        elif hinge == "right":
            at, vertical = (x0 + inset, yf, (z0 + z1) / 2), True
        elif hinge == "bottom":
            at, vertical = ((x0 + x1) / 2, yf, z1 - inset), False
        elif hinge == "top":
            at, vertical = ((x0 + x1) / 2, yf, z0 + inset), False
        else:
            at, vertical = ((x0 + x1) / 2, yf, z1 - min(0.05, (z1 - z0) / 3)), False
        span = (z1 - z0) if vertical else (x1 - x0)
        self.handle_piece(front, at, self.s.handle, vertical, min(0.5 * span, float(self.rng.uniform(0.1, 0.3))))

    def handle_piece(self, front: Part, at, style: str, vertical: bool, length: float = 0.12) -> Part:
        x, y, z = at
        standoff = float(self.rng.uniform(0.022, 0.035))
        if style == "knob":
            r = float(self.rng.uniform(0.011, 0.018))
            pieces = [cylinder((x, y - standoff / 2, z), r * 0.5, standoff, 1, 8),
                      cylinder((x, y - standoff - 0.006, z), r, 0.012, 1)]
        else:
            r = float(self.rng.uniform(0.005, 0.008))
            ax = 2 if vertical else 0
            ends = [np.array([x, y - standoff / 2, z]) for _ in range(2)]
            ends[0][ax] -= length / 2 - 0.015
            ends[1][ax] += length / 2 - 0.015
            pieces = [cylinder((x, y - standoff - r, z), r, length, ax, 10)]
            pieces += [cylinder(tuple(e), r * 0.8, standoff, 1, 8) for e in ends]
        mass = float(self.rng.uniform(0.02, 0.25))
        return self.model.add(Part(self._name("handle"), pieces, mass, front.name, FIXED))
