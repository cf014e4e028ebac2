"""What the interactive system may do to a scene, and nothing more: scan, look, pull, reset.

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

from houseditto.sim.camera import SensorNoise
from houseditto.sim.gripper import FloatingBallGripper, PullConfig
from houseditto.sim.sensing import ObserveConfig, ScanConfig, observe_object, scan_scene
from houseditto.types import PointCloud, PullObservation, ScenePointCloud


class SimRobot:
    """A robot in a simulated scene (context manager; owns the PyBullet world)."""

    def __init__(self, scene, scan: ScanConfig, observe: ObserveConfig, pull: PullConfig | None = None,
                 noise: SensorNoise | None = None, seed: int = 0):
        from houseditto.sim.world import PyBulletWorld

        self.world = PyBulletWorld(scene)
        self.scan_cfg, self.observe_cfg, self.noise = scan, observe, noise
        self.gripper = FloatingBallGripper(self.world, pull or PullConfig())
        self._start = self.world.save_state()
        self._rng = np.random.default_rng(seed)

    def scan(self, progress: bool = False) -> ScenePointCloud:
        return scan_scene(self.world, self.scan_cfg, self.noise, seed=int(self._rng.integers(1 << 31)),
                          progress=progress)

    def observe(self, centre, normal) -> PointCloud:
        """Fused partial cloud around ``centre`` (3,) m seen from the side ``normal`` points to;
        ``meta['camera_eyes']`` lists the (V, 3) camera positions (for orienting normals)."""
        obs = observe_object(self.world, centre, normal, self.observe_cfg, self.noise,
                             seed=int(self._rng.integers(1 << 31)))
        obs.cloud.meta["camera_eyes"] = obs.camera_eyes.tolist()
        return obs.cloud

    def pull(self, point, normal, direction, distance_m: float) -> PullObservation:
        return self.gripper.pull(point, normal, direction, distance_m).observed

    def reset(self) -> None:
        self.world.restore_state(self._start)

    def close(self) -> None:
        self.world.close()

    def __enter__(self) -> SimRobot:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
