"""A robot in a simulated scene: the :class:`~houseditto.robot.Robot` protocol over PyBullet.

:class:`SimRobot` wraps a simulated scene (:class:`~houseditto.sim.world.PyBulletWorld`, the
floating-ball gripper and the cameras). The pipeline only reads what a robot observes — clouds
(xyz + rgb, world frame, metres) and the gripper's contact before and after a pull
(:class:`~houseditto.types.PullObservation`) — never the simulator's joints. The clouds keep their
per-point truth for evaluation code (:mod:`houseditto.eval.scene_match`); the pipeline ignores it.

:meth:`SimRobot.reset` returns the scene to the state it was scanned in (a person closing what was
opened, as the paper's simulator reset between interactions): each part is explored from its
scanned state, which is also the zero state of the exported URDF.
"""

from __future__ import annotations

import numpy as np

from houseditto.robot import Observation
from houseditto.sim.camera import SensorNoise
from houseditto.sim.gripper import FloatingBallGripper, PullConfig
from houseditto.sim.sensing import ObserveConfig, ScanConfig, observe_object, scan_scene
from houseditto.types import PullObservation, ScenePointCloud

SEED_RANGE = 1 << 31
"""Noise seeds are drawn from [0, SEED_RANGE)."""


class SimRobot:
    """A robot in a simulated scene (context manager; owns the PyBullet world)."""

    def __init__(self, scene, scan: ScanConfig, observe: ObserveConfig, pull: PullConfig | None = None,
                 noise: SensorNoise | None = None, seed: int = 0):
        from houseditto.sim.world import PyBulletWorld

        self.world = PyBulletWorld(scene)
        self.scan_cfg, self.observe_cfg, self.noise = scan, observe, noise
        self.gripper = FloatingBallGripper(self.world, pull or PullConfig())
        self.scanned_state = self.world.save_state()
        """The saved state the scene was scanned in (:meth:`reset` returns to it)."""
        self._rng = np.random.default_rng(seed)

    def scan(self, progress: bool = False) -> ScenePointCloud:
        return scan_scene(self.world, self.scan_cfg, self.noise, seed=self._next_seed(), progress=progress)

    def _next_seed(self) -> int:
        """A fresh sensor-noise seed from the robot's generator (31 bits: PyBullet and NumPy take it)."""
        return int(self._rng.integers(SEED_RANGE))

    def observe(self, centre, normal) -> Observation:
        """Fused partial cloud around ``centre`` (3,) m seen from the side ``normal`` points to, and the
        (V, 3) positions of the cameras it was fused from."""
        obs = observe_object(self.world, centre, normal, self.observe_cfg, self.noise, seed=self._next_seed())
        return Observation(obs.cloud, np.asarray(obs.camera_eyes, np.float64))

    def pull(self, point, normal, direction, distance_m: float) -> PullObservation:
        return self.gripper.pull(point, normal, direction, distance_m).observed

    def reset(self) -> None:
        self.world.restore_state(self.scanned_state)

    def close(self) -> None:
        self.world.close()

    def __enter__(self) -> SimRobot:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
