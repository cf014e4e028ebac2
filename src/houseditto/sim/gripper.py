"""The floating-ball gripper: single-point contact, a rigid pseudo-link, a compliant pull, release.

The ball (0.1 kg, radius ``BALL_RADIUS_M``, collisions off) is teleported to the contact point,
linked to the touched part by a point-to-point constraint and driven by a fixed constraint to the
world whose target is kept ``lead_m`` ahead of the current contact in the pull direction, with at
most ``max_force_n`` newtons. A door's handle therefore follows its arc while the pull direction
stays fixed. The pull stops after the contact has travelled ``distance_m``, or when it stalls.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from houseditto.conventions import PULL_M, quat_to_matrix, unit
from houseditto.types import PullObservation, PullResult, PullTruth

BALL_RADIUS_M = 0.015
"""Radius of the floating ball that stands for the gripper (m)."""
BALL_MASS_KG = 0.1
"""Its mass (kg): light against any part, so the drive's force, not its inertia, moves the part."""
GRASP_MAX_FORCE_N = 1e4
"""Strength of the point-to-point constraint holding the ball to the grasped link (N): a grasp
that does not slip (the drive's ``max_force_n`` limits the pull)."""
RAY_START_M = 0.002
"""The room test's rays start this far out of the surface: a ray starting inside a solid reports no hit."""


@dataclass(frozen=True)
class PullConfig:
    """One compliant pull of the floating ball (metres, newtons, simulation steps)."""

    distance_m: float = PULL_M
    """Contact path length to pull before stopping (m)."""
    lead_m: float = 0.02
    """The driving target is kept this far ahead of the contact along the pull direction (m)."""
    max_force_n: float = 30.0
    """Largest force of the driving constraint (N)."""
    max_steps: int = 1200
    """Simulation steps at most per pull."""
    clearance_m: float = 0.10
    """Free space needed in front of the surface for the ball to be placed (m)."""
    stall_window: int = 30
    """Steps over which progress is measured for the stall test."""
    stall_progress_m: float = 0.003
    """The pull stops when the contact moved less than this over ``stall_window`` steps (m)."""
    touch_reach_m: float = 0.03
    """The grasp finds the surface along a ray from this far in front of the grasp point to as far
    behind it (m)."""
    path_samples: int = 17
    """The contact's path is reported as this many of its positions, evenly spaced over the pull's
    steps, both ends included (the hand's trajectory, as an arm's encoders give it)."""


def pull_directions(normal) -> dict[str, np.ndarray]:
    """The paper's pull directions for a surface with outward ``normal`` (3,): backward (away from
    the surface), left and right (horizontal, as seen by a robot facing the surface)."""
    n = unit(normal)
    forward = -n
    side = np.cross(forward, [0.0, 0.0, 1.0])
    if np.linalg.norm(side) < 1e-6:  # horizontal surface: any horizontal pair
        side = np.array([0.0, 1.0, 0.0])
    right = unit(side)
    return {"backward": n, "left": -right, "right": right}


class FloatingBallGripper:
    """Pulls parts of a :class:`~houseditto.sim.world.PyBulletWorld`."""

    def __init__(self, world, cfg: PullConfig = PullConfig()):
        self.world = world
        self.cfg = cfg

    def has_room(self, point, normal) -> bool:
        """Collision check: a ball fits in front of ``point`` along ``normal`` for ``clearance_m``."""
        pb, cid = self.world.pb, self.world.cid
        n = unit(normal)
        a, b = _perp_pair(n)
        starts, ends = [], []
        for off in ((0, 0), (1, 0), (-1, 0), (0, 1), (0, -1)):
            o = np.asarray(point) + BALL_RADIUS_M * (off[0] * a + off[1] * b)
            starts.append(o + n * RAY_START_M)
            ends.append(o + n * (BALL_RADIUS_M + self.cfg.clearance_m))
        hits = pb.rayTestBatch([list(s) for s in starts], [list(e) for e in ends], physicsClientId=cid)
        return all(h[0] < 0 for h in hits)

    def touch(self, point, normal):
        """The (body, link, world contact point) a short ray along −normal hits near ``point``, or None."""
        pb, cid = self.world.pb, self.world.cid
        n = unit(normal)
        reach = self.cfg.touch_reach_m
        hit = pb.rayTest(list(np.asarray(point) + n * reach), list(np.asarray(point) - n * reach),
                         physicsClientId=cid)[0]
        if hit[0] < 0:
            return None
        return hit[0], hit[1], np.asarray(hit[3], dtype=np.float64)

    def pull(self, point, normal, direction, distance_m: float | None = None) -> PullResult:
        """Grasp at ``point`` (3,) m on a surface with outward ``normal``, pull along ``direction``.

        Returns what a robot observes and, separately, the simulator truth (joint deltas).
        """
        world, pb, cid, cfg = self.world, self.world.pb, self.world.cid, self.cfg
        distance = cfg.distance_m if distance_m is None else float(distance_m)
        d = unit(direction)
        q0 = world.joint_positions()
        point = np.asarray(point, dtype=np.float64)
        world.refresh_collision()
        touched = self.touch(point, normal) if self.has_room(point, normal) else None
        if touched is None:
            obs = PullObservation(False, point, point, 0.0, 0.0, False, 0)
            return PullResult(obs, PullTruth({j.name: 0.0 for j in world.joints}, -1, -1))
        body, link, contact = touched
        ball_col = pb.createCollisionShape(pb.GEOM_SPHERE, radius=BALL_RADIUS_M, physicsClientId=cid)
        ball = pb.createMultiBody(BALL_MASS_KG, ball_col, -1, list(contact), physicsClientId=cid)
        pb.setCollisionFilterGroupMask(ball, -1, 0, 0, physicsClientId=cid)
        if link >= 0:
            com_pos, com_orn = pb.getLinkState(body, link, computeForwardKinematics=True, physicsClientId=cid)[:2]
        else:
            com_pos, com_orn = pb.getBasePositionAndOrientation(body, physicsClientId=cid)
        local = quat_to_matrix(com_orn).T @ (contact - np.asarray(com_pos))
        grasp = pb.createConstraint(ball, -1, body, link, pb.JOINT_POINT2POINT, [0, 0, 0], [0, 0, 0],
                                    list(local), physicsClientId=cid)
        pb.changeConstraint(grasp, maxForce=GRASP_MAX_FORCE_N, physicsClientId=cid)
        drive = pb.createConstraint(ball, -1, -1, -1, pb.JOINT_FIXED, [0, 0, 0], [0, 0, 0], list(contact),
                                    physicsClientId=cid)
        pos = contact.copy()
        path, steps, stalled = 0.0, 0, False
        history = [pos]
        while path < distance and steps < cfg.max_steps:
            target = pos + d * cfg.lead_m
            pb.changeConstraint(drive, list(target), maxForce=cfg.max_force_n, physicsClientId=cid)
            pb.stepSimulation(physicsClientId=cid)
            new = np.asarray(pb.getBasePositionAndOrientation(ball, physicsClientId=cid)[0])
            path += float(np.linalg.norm(new - pos))
            pos = new
            steps += 1
            history.append(pos)
            if steps >= cfg.stall_window and np.linalg.norm(pos - history[-cfg.stall_window]) < cfg.stall_progress_m:
                stalled = True
                break
        pb.removeConstraint(drive, physicsClientId=cid)
        pb.removeConstraint(grasp, physicsClientId=cid)
        pb.removeBody(ball, physicsClientId=cid)
        world.hold_still()
        q1 = world.joint_positions()
        samples = np.linspace(0, len(history) - 1, min(cfg.path_samples, len(history))).round().astype(int)
        obs = PullObservation(True, contact, pos, float(np.linalg.norm(pos - contact)), path, stalled, steps,
                              np.array([history[i] for i in samples], dtype=np.float64))
        truth = PullTruth({j.name: float(v) for j, v in zip(world.joints, q1 - q0)},
                          world.body_to_object.get(body, -1), world.part_of(body, link))
        return PullResult(obs, truth)


def _perp_pair(n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    ref = np.array([0.0, 0.0, 1.0]) if abs(n[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    a = unit(np.cross(n, ref))
    return a, np.cross(n, a)
