"""Domain randomisation: what the networks could use as a shortcut, drawn anew for every object.

Applied to an :class:`~houseditto.assets.urdf_model.ArticulatedModel` after its category built it
(so a category's own draws, and every apartment of the plain generator, stay as they were):

* **looks** (:func:`repaint`): the category's palette, uniform grey, one colour for the whole object
  (carcass and fronts alike), a random colour per link, or a random colour per box (the nearest a
  box scene gets to a noise texture);
* **build style** (:func:`draw_style`): gaps between fronts of 1–6 mm and every handle shape
  (bar, knob, none, edge pull, recessed grip) at random odds;
* **proportions** (:func:`stretch`): the whole object scaled by a separate factor along each axis;
* **physics** (:func:`reweigh`): link masses from grams to tens of kilograms (log-uniform factor)
  and joint damping over two orders of magnitude.

Every draw comes from the caller's generator: a scene is a deterministic function of its seed.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from houseditto.assets.parts import HANDLE_STYLES, BuildStyle
from houseditto.assets.urdf_model import ArticulatedModel, Box

LOOKS = ("palette", "grey", "mono", "per_link", "per_box")
"""Colour schemes :func:`repaint` draws from."""


@dataclass(frozen=True)
class Randomisation:
    """Ranges of the domain randomisation (see the module docstring)."""

    look_p: tuple[float, ...] = (0.25, 0.25, 0.2, 0.15, 0.15)
    """Probabilities of :data:`LOOKS` (palette, grey, mono, per_link, per_box)."""
    grey_range: tuple[float, float] = (0.35, 0.85)
    """Brightness range of a uniform grey look."""
    tint_sigma: float = 0.03
    """σ of the faint per-box tint added to grey and mono looks (rgb units)."""
    gap_m: tuple[float, float] = (0.001, 0.006)
    """Range of the gap between neighbouring fronts (m)."""
    stretch: tuple[float, float] = (0.75, 1.35)
    """Range of the scale factor along each object axis (drawn separately per axis)."""
    mass_factor: tuple[float, float] = (0.05, 4.0)
    """Range of the log-uniform factor on each movable link's mass."""
    min_mass_kg: float = 0.05
    """Lightest movable link (kg)."""
    damping: tuple[float, float] = (0.05, 3.0)
    """Range of the log-uniform joint damping."""


def _log_uniform(rng: np.random.Generator, lo: float, hi: float) -> float:
    return float(np.exp(rng.uniform(np.log(lo), np.log(hi))))


def draw_style(rng: np.random.Generator, cfg: Randomisation = Randomisation()) -> BuildStyle:
    """A build style: a random front gap and random odds over every handle shape."""
    odds = rng.dirichlet(np.ones(len(HANDLE_STYLES)))
    return BuildStyle(gap_m=float(rng.uniform(*cfg.gap_m)), handle_styles=HANDLE_STYLES,
                      handle_p=tuple(float(p) for p in odds / odds.sum()))


def _rgba(rgb) -> tuple[float, float, float, float]:
    r, g, b = np.clip(np.asarray(rgb, dtype=float), 0.02, 0.98)
    return (float(r), float(g), float(b), 1.0)


def repaint(model: ArticulatedModel, rng: np.random.Generator, cfg: Randomisation = Randomisation()) -> str:
    """Recolour ``model`` in place by a drawn look; returns the look's name."""
    look = str(LOOKS[rng.choice(len(LOOKS), p=cfg.look_p)])
    if look == "palette":
        return look
    base = np.full(3, rng.uniform(*cfg.grey_range)) if look == "grey" else rng.uniform(0.05, 0.95, 3)
    for link in model.links:
        link_c = rng.uniform(0.05, 0.95, 3) if look == "per_link" else base
        recoloured = []
        for box in link.boxes:
            if look == "per_box":
                c = rng.uniform(0.05, 0.95, 3)
            elif look == "per_link":
                c = link_c
            else:
                c = base + rng.normal(0.0, cfg.tint_sigma, 3)
            recoloured.append(replace(box, rgba=_rgba(c)))
        link.boxes = recoloured
    return look


def stretch(model: ArticulatedModel, factors) -> None:
    """Scale ``model`` in place by ``factors`` (3,) along its object axes: box sizes and centres,
    joint origins, prismatic travel along the joint's (axis-aligned) direction; masses by volume."""
    f = np.asarray(factors, dtype=float)
    for link in model.links:
        link.boxes = [Box(tuple(map(float, np.asarray(b.size) * f)), tuple(map(float, np.asarray(b.centre) * f)),
                          b.rgba) for b in link.boxes]
        link.mass_kg = float(link.mass_kg * np.prod(f))
    for j in model.joints:
        j.origin = tuple(map(float, np.asarray(j.origin) * f))
        if j.joint_type == "prismatic":
            along = float(np.abs(np.asarray(j.axis)) @ f)
            j.lower, j.upper = j.lower * along, j.upper * along


def reweigh(model: ArticulatedModel, rng: np.random.Generator, cfg: Randomisation = Randomisation()) -> None:
    """Draw every movable link's mass factor and every joint's damping (in place)."""
    movable = {j.child for j in model.joints if j.movable}
    for link in model.links:
        if link.name in movable:
            link.mass_kg = max(cfg.min_mass_kg, link.mass_kg * _log_uniform(rng, *cfg.mass_factor))
    for j in model.joints:
        j.damping = _log_uniform(rng, *cfg.damping)


def randomise(model: ArticulatedModel, rng: np.random.Generator, cfg: Randomisation = Randomisation(),
              stretch_model: bool = True) -> ArticulatedModel:
    """Proportions, physics and looks of one object (in place; returned for chaining)."""
    if stretch_model:
        stretch(model, rng.uniform(*cfg.stretch, 3))
    reweigh(model, rng, cfg)
    repaint(model, rng, cfg)
    return model

