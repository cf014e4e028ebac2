"""Up-axis conventions of input files: a y-up frame and the z-up world frame, both ways."""

from __future__ import annotations

import numpy as np


def to_z_up(xyz: np.ndarray, up: str) -> np.ndarray:
    """(N, 3) points of a frame whose up axis is ``up`` ("z" or "y") in the z-up world frame."""
    if up == "z":
        return xyz
    if up == "y":
        return np.stack([xyz[:, 0], -xyz[:, 2], xyz[:, 1]], 1)
    raise ValueError(f"up must be 'z' or 'y', got {up!r}")


def from_z_up(xyz: np.ndarray, up: str) -> np.ndarray:
    """The inverse of :func:`to_z_up`: z-up points back into a frame whose up axis is ``up``."""
    if up == "z":
        return xyz
    if up == "y":
        return np.stack([xyz[:, 0], xyz[:, 2], -xyz[:, 1]], 1)
    raise ValueError(f"up must be 'z' or 'y', got {up!r}")
