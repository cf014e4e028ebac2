"""A robot in a simulated scene: the :class:`~houseditto.robot.Robot` protocol over PyBullet.

:class:`SimRobot` wraps a simulated scene (:class:`~houseditto.sim.world.PyBulletWorld`, the
floating-ball gripper and the cameras). The pipeline only reads what a robot observes — clouds
(xyz + rgb, world frame, metres) and the gripper's contact before and after a pull
(:class:`~houseditto.types.PullObservation`) — never the simulator's joints. The clouds keep their
per-point truth for evaluation code (:mod:`houseditto.eval.scene_match`); the pipeline ignores it.

:meth:`SimRobot.reset` returns the scene to the state it was scanned in (a person closing what was
opened, as the paper's simulator reset between interactions): each part is explored from its
scanned state, which is also the zero state of the exported URDF. The scene is scanned as loaded, and
the reset reloads it (:meth:`~houseditto.sim.world.PyBulletWorld.reload`): a try's outcome is a
function of the try alone, not of the tries before it.

Simulator faults: after every pull the world is checked (:class:`FaultConfig`): a joint value or a
contact that is not finite, a joint far outside its limits, or a fixed object's base that moved is a
fault. The world is then restored to its state before the pull, the reason is recorded in
:attr:`SimRobot.faults`, and the pull is reported as one that moved nothing, so the run goes on.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from houseditto.robot import Observation
from houseditto.sim.camera import SensorNoise
from houseditto.sim.gripper import FloatingBallGripper, PullConfig
from houseditto.sim.sensing import ObserveConfig, ScanConfig, observe_object, scan_scene
from houseditto.types import PullObservation, ScenePointCloud

SEED_RANGE = 1 << 31
"""Noise seeds are drawn from [0, SEED_RANGE)."""


@dataclass(frozen=True)
class FaultConfig:
    """What counts as a simulator fault after a pull."""

    limit_margin: float = 0.1
    """A joint this far beyond its limits (rad or m) is a fault (the solver lets them give a little)."""
    base_drift_m: float = 0.01
    """A fixed object's base that moved this far (m) is a fault."""


def _base_positions(world) -> np.ndarray:
    pb = world.pb
    return np.array([pb.getBasePositionAndOrientation(b, physicsClientId=world.cid)[0] for b in world.bodies])


class SimRobot:
    """A robot in a simulated scene (context manager; owns the PyBullet world). ``render_helpers``:
    processes that render its looks' views side by side with this one
    (:class:`~houseditto.sim.side_render.SideRenderer`; 0: every view here, one after the other)."""

    def __init__(self, scene, scan: ScanConfig, observe: ObserveConfig, pull: PullConfig | None = None,
                 noise: SensorNoise | None = None, seed: int = 0, faults: FaultConfig = FaultConfig(),
                 render_helpers: int = 0):
        from houseditto.sim.side_render import SideRenderer
        from houseditto.sim.world import PyBulletWorld

        self.world = PyBulletWorld(scene)
        if render_helpers > 0:  # the same clouds, sooner where cores are idle (houseditto.sim.side_render)
            self.world.side_renderer = SideRenderer(scene, render_helpers)
        self.scan_cfg, self.observe_cfg, self.noise = scan, observe, noise
        self.gripper = FloatingBallGripper(self.world, pull or PullConfig())
        self._rng = np.random.default_rng(seed)
        self.fault_cfg = faults
        self.faults: list[str] = []
        """Why each faulty pull was undone (module docstring)."""
        self._bases = _base_positions(self.world)
        q0 = self.world.joint_positions()  # the load state, which the joints' limits are relative to
        self._lower = q0 + np.array([j.lower for j in self.world.joints]).reshape(q0.shape)
        self._upper = q0 + np.array([j.upper for j in self.world.joints]).reshape(q0.shape)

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
        before = self.world.save_state()
        try:
            observed = self.gripper.pull(point, normal, direction, distance_m).observed
            reason = self.fault(observed)
            if reason is None:
                return observed
            self.world.restore_state(before)
            self.world.refresh_collision()
            self.faults.append(reason)
            p = np.asarray(point, np.float64)
            return PullObservation(False, p, p, 0.0, 0.0, True, 0)
        finally:
            self.world.pb.removeState(before, physicsClientId=self.world.cid)

    def fault(self, observed: PullObservation) -> str | None:
        """Why the world after a pull is faulty, or None (module docstring)."""
        w, cfg = self.world, self.fault_cfg
        q = w.joint_positions()
        if not np.all(np.isfinite(q)):
            return "a joint value is not finite"
        path = () if observed.contact_path is None else observed.contact_path
        if not (np.all(np.isfinite(observed.contact_before)) and np.all(np.isfinite(observed.contact_after))
                and np.all(np.isfinite(path))):
            return "the gripper's contact is not finite"
        out = np.flatnonzero((q < self._lower - cfg.limit_margin) | (q > self._upper + cfg.limit_margin))
        if len(out):
            return f"joint {w.joints[out[0]].name} at {q[out[0]]:.3g}, outside its limits"
        drift = np.linalg.norm(_base_positions(w) - self._bases, axis=1)
        if len(drift) and (not np.all(np.isfinite(drift)) or drift.max() > cfg.base_drift_m):
            return f"a fixed object's base moved {np.nanmax(drift):.3g} m"
        return None

    def reset(self) -> None:
        """The scene as it was scanned: as loaded (module docstring)."""
        self.world.reload()

    def close(self) -> None:
        if self.world.side_renderer is not None:
            self.world.side_renderer.close()
        self.world.close()

    def __enter__(self) -> SimRobot:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
