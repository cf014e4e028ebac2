"""What a robot may do to a scene and what it sees: the :class:`Robot` protocol and the
:class:`Observation` / :class:`Interaction` values at the interactive pipeline's boundary.

A simulated scene (:class:`houseditto.sim.robot.SimRobot`), a scripted robot in tests, recorded input
(:mod:`houseditto.pipeline.recorded`) or a real robot's driver provide them. Every position is world
frame (z up), metres.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from houseditto.types import PointCloud, PullObservation, ScenePointCloud


@dataclass(frozen=True)
class Observation:
    """What a robot sees of a place: a fused cloud (world frame, metres) and the positions ``eyes``
    (V, 3) float64, metres, world frame, of the cameras it was fused from — ``None`` when unknown (a
    user's recorded file may not say)."""

    cloud: PointCloud
    eyes: np.ndarray | None = None


@dataclass(frozen=True)
class Interaction:
    """One observed interaction: the place seen ``before`` and ``after`` a part was moved, and the
    contact point (3,) float64, metres, world frame, before and after (where the hand or gripper
    touched the part, and where that point of the part ended up), and ``contact_path`` (K, 3) float64,
    the contact's positions along the way, ends included — ``None`` when not recorded."""

    before: Observation
    after: Observation
    contact_before: np.ndarray
    contact_after: np.ndarray
    contact_path: np.ndarray | None = None

    @classmethod
    def of_arrays(cls, before_xyz, before_rgb, after_xyz, after_rgb, contact_before, contact_after,
                  eyes: tuple | None = None, contact_path=None) -> Interaction:
        """An interaction from bare arrays: clouds (N, 3) xyz metres and rgb in [0, 1], contacts (3,),
        ``eyes`` the (before, after) camera positions (V, 3) or None, ``contact_path`` the contact's
        positions along the pull (K, 3) or None."""
        eb, ea = (None, None) if eyes is None else (np.asarray(e, np.float64) for e in eyes)
        before, after = PointCloud(before_xyz, before_rgb), PointCloud(after_xyz, after_rgb)
        path = None if contact_path is None else np.asarray(contact_path, np.float64)
        return cls(Observation(before, eb), Observation(after, ea), np.asarray(contact_before, np.float64),
                   np.asarray(contact_after, np.float64), path)

    @property
    def eyes(self) -> tuple[np.ndarray, np.ndarray] | None:
        """The (before, after) camera positions, or ``None`` when either is unknown."""
        if self.before.eyes is None or self.after.eyes is None:
            return None
        return self.before.eyes, self.after.eyes


class Robot(Protocol):
    """What the interactive system may do to a scene, and nothing more: scan, look, pull, reset.

    A simulated scene (:class:`houseditto.sim.robot.SimRobot`), a scripted robot in tests, or a real
    robot's driver satisfy it. Every position is world frame (z up), metres."""

    def scan(self, progress: bool = False) -> ScenePointCloud:
        """The whole scene, fused and voxel-downsampled; ``meta['viewpoints']`` lists the camera eyes."""
        ...

    def observe(self, centre: np.ndarray, normal: np.ndarray) -> Observation:
        """A fused partial cloud around ``centre`` (3,) seen from the side unit ``normal`` points to."""
        ...

    def pull(self, point: np.ndarray, normal: np.ndarray, direction: np.ndarray,
             distance_m: float) -> PullObservation:
        """Grasp the surface at ``point`` (facing ``normal``) and pull along unit ``direction`` until the
        contact has travelled ``distance_m`` or stops; the part stays where the pull left it."""
        ...

    def reset(self) -> None:
        """Return the scene to the state it was scanned in."""
        ...
