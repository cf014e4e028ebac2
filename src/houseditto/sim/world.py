"""The PyBullet world: loads a :class:`SceneSpec`, exposes joints, ground truth and state save/restore.

Physics model: DIRECT mode, time step 1/240 s, **no gravity** (parts keep the pose they are left in,
like damped hinges; a pulled oven door does not fall to its stop), every joint motor replaced by a
small friction (``JOINT_FRICTION``) — PyBullet's default velocity motors would brake every joint.
Ground truth is read from the URDF joints as loaded (one path for generated and user scenes).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from houseditto.assets.scene_spec import FLOOR_SLAB_MARGIN_KEY, SceneSpec
from houseditto.conventions import PRISMATIC, REVOLUTE, closest_point_on_line, quat_to_matrix
from houseditto.errors import InputFileError
from houseditto.types import JointSpec

TIME_STEP_S = 1.0 / 240.0
JOINT_FRICTION = 1.0
"""Force (N) or torque (N·m) of the velocity motor left on every joint: acts as joint friction."""
FLOOR_SLAB_THICKNESS_M = 0.05
"""Thickness of the floor slab the world adds when a scene asks for one (``meta.floor_slab_margin_m``)."""
FLOOR_SLAB_RGBA = (0.55, 0.55, 0.53, 1.0)
"""Its colour: a plain grey."""


@dataclass(frozen=True)
class JointHandle:
    """Where a movable joint lives in PyBullet: body unique id and joint (= child link) index."""

    body: int
    joint: int
    scale: float = 1.0
    """Metres (or radians) per unit of PyBullet's joint value: a prismatic joint moves its child by
    the value times the length of the URDF axis (``0 0 2`` moves it 2 m per unit), a revolute one turns it
    by the value itself."""


class PyBulletWorld:
    """A loaded scene. ``joints`` (ground truth, world frame, at load state) and ``handles`` share order.

    Use as a context manager or call :meth:`close`; each world owns its own PyBullet connection.
    """

    def __init__(self, scene: SceneSpec):
        import pybullet as pb

        self.pb = pb
        self.scene = scene
        self.side_renderer = None
        """A :class:`~houseditto.sim.side_render.SideRenderer` of this scene that renders batches of
        views side by side in other processes (:func:`~houseditto.sim.camera.render_views`; the same
        images), owned by whoever set it; None: every view is rendered here."""
        self._load()

    def _load(self) -> None:
        """Connect a PyBullet client and load :attr:`scene` into it."""
        pb = self.pb
        scene = self.scene
        self.cid = pb.connect(pb.DIRECT)
        pb.setGravity(0, 0, 0, physicsClientId=self.cid)
        pb.setTimeStep(TIME_STEP_S, physicsClientId=self.cid)
        self.bodies: list[int] = []
        for obj in scene.objects:
            try:
                body = pb.loadURDF(str(obj.urdf), list(obj.position), list(obj.orientation_xyzw),
                                   useFixedBase=obj.fixed_base, globalScaling=obj.scale,
                                   physicsClientId=self.cid)
            except pb.error:
                self.close()
                where = scene.path or "scene"
                raise InputFileError(where, f"PyBullet could not load URDF {obj.urdf}") from None
            self.bodies.append(body)
        self.body_to_object = {b: i for i, b in enumerate(self.bodies)}
        self.handles: list[JointHandle] = []
        self.joints: list[JointSpec] = []
        self._link_part: dict[tuple[int, int], int] = {}
        for oi, body in enumerate(self.bodies):
            self._index_body(oi, body)
        margin = scene.meta.get(FLOOR_SLAB_MARGIN_KEY)
        if margin is not None:
            self._add_floor_slab(margin)
        self._label_tables()

    # --- loading ----------------------------------------------------------------------------------
    def _add_floor_slab(self, margin) -> None:
        """A static grey slab, top at z = 0, under every loaded body's footprint grown by ``margin``
        (m, validated by :func:`~houseditto.assets.scene_spec.load_scene`): the floor of a scene that brings
        none (a lone URDF). Part of :meth:`scene_bounds`; no object."""
        pb, cid = self.pb, self.cid
        lo, hi = self.scene_bounds()
        half = np.array([(hi[0] - lo[0]) / 2 + margin, (hi[1] - lo[1]) / 2 + margin, FLOOR_SLAB_THICKNESS_M / 2])
        centre = [(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, -FLOOR_SLAB_THICKNESS_M / 2]
        shape = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=half.tolist(), physicsClientId=cid)
        look = pb.createVisualShape(pb.GEOM_BOX, halfExtents=half.tolist(), rgbaColor=FLOOR_SLAB_RGBA,
                                    physicsClientId=cid)
        self.bodies.append(pb.createMultiBody(0.0, shape, look, centre, physicsClientId=cid))

    def _index_body(self, object_index: int, body: int) -> None:
        pb, cid = self.pb, self.cid
        obj = self.scene.objects[object_index]
        n = pb.getNumJoints(body, physicsClientId=cid)
        infos = [pb.getJointInfo(body, j, physicsClientId=cid) for j in range(n)]
        part_of_link: dict[int, int] = {}
        for j, info in enumerate(infos):
            jtype = info[2]
            if jtype not in (pb.JOINT_REVOLUTE, pb.JOINT_PRISMATIC):
                continue
            pb.setJointMotorControl2(body, j, pb.VELOCITY_CONTROL, targetVelocity=0.0, force=JOINT_FRICTION,
                                     physicsClientId=cid)
            part_of_link[j] = len(self.joints)
            scale = float(np.linalg.norm(info[13])) if jtype == pb.JOINT_PRISMATIC else 1.0
            self.handles.append(JointHandle(body, j, scale))
            self.joints.append(self._joint_spec(object_index, obj, body, j, info, scale))
        # every link belongs to its nearest movable ancestor (a handle on a fixed joint, say)
        for j in range(n):
            k = j
            while k >= 0 and k not in part_of_link:
                k = infos[k][16]
            self._link_part[(body, j)] = part_of_link.get(k, -1) if k >= 0 else -1

    def _joint_spec(self, object_index, obj, body, j, info, scale: float) -> JointSpec:
        pb, cid = self.pb, self.cid
        ls = pb.getLinkState(body, j, computeForwardKinematics=True, physicsClientId=cid)
        # PyBullet gives the joint axis in the child's inertial (centre-of-mass) frame, ls[1]; the joint
        # origin is the URDF link frame's, ls[4]: they differ when a URDF rotates its inertial origin
        frame_pos, inertial_rot = np.asarray(ls[4]), quat_to_matrix(ls[1])
        axis = inertial_rot @ np.asarray(info[13], dtype=np.float64)
        if np.linalg.norm(axis) < 1e-9:
            raise InputFileError(obj.urdf, f"joint {info[1].decode()!r} has a zero axis")
        axis /= np.linalg.norm(axis)
        lo_aabb, hi_aabb = pb.getAABB(body, j, physicsClientId=cid)
        centre = (np.asarray(lo_aabb) + np.asarray(hi_aabb)) / 2.0
        jtype = REVOLUTE if info[2] == pb.JOINT_REVOLUTE else PRISMATIC
        pivot = closest_point_on_line(centre, frame_pos, axis)
        lower, upper = float(info[8]), float(info[9])
        if lower > upper:  # continuous joint or no limit given: unbounded revolute
            lower, upper = -np.inf, np.inf
        lower, upper = lower * scale, upper * scale
        state = pb.getJointState(body, j, physicsClientId=cid)[0] * scale
        return JointSpec(
            name=f"{obj.name}/{info[1].decode()}", object_index=object_index, object_name=obj.name,
            category=obj.category, joint_type=jtype, axis=axis, pivot=pivot, lower=lower - state,
            upper=upper - state, child_link=info[12].decode(), link_index=j, part_centre=centre)

    def _label_tables(self) -> None:
        """Look-up tables of :meth:`labels`: the object of each body id, the part of each (body id, link + 1)."""
        top = max(self.bodies, default=-1) + 1
        links = max((j for _, j in self._link_part), default=-1) + 2
        self._object_of_body = np.full(top, -1, dtype=np.int32)
        for body, index in self.body_to_object.items():
            self._object_of_body[body] = index
        self._part_of_link = np.full((top, links), -1, dtype=np.int32)
        for (body, link), part in self._link_part.items():
            self._part_of_link[body, link + 1] = part

    # --- queries ----------------------------------------------------------------------------------
    def labels(self, codes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(object index, part index) (int32, each shaped as ``codes``) of segmentation codes ≥ 0
        (``body | (link + 1) << 24``, PyBullet's ``ER_SEGMENTATION_MASK_OBJECT_AND_LINKINDEX``):
        ``body_to_object`` and :meth:`part_of` of each, -1 where none."""
        codes = np.asarray(codes, dtype=np.int64)
        body, link = codes & ((1 << 24) - 1), (codes >> 24) - 1
        top, links = self._part_of_link.shape
        if len(codes) and (body.max() >= top or link.max() + 1 >= links):  # a body or link the tables lack
            kinds, inverse = np.unique(codes, return_inverse=True)
            kb, kl = kinds & ((1 << 24) - 1), (kinds >> 24) - 1
            obj = np.array([self.body_to_object.get(int(b), -1) for b in kb], dtype=np.int32)
            part = np.array([self.part_of(int(b), int(k)) for b, k in zip(kb, kl)], dtype=np.int32)
            return obj[inverse].reshape(codes.shape), part[inverse].reshape(codes.shape)
        return self._object_of_body[body], self._part_of_link[body, link + 1]

    def part_of(self, body: int, link: int) -> int:
        """Index into :attr:`joints` of the movable part a (body, link) belongs to, -1 when static."""
        if link < 0:
            return -1
        return self._link_part.get((body, link), -1)

    def joint_positions(self) -> np.ndarray:
        """(J,) current joint values (rad or m), in :attr:`joints` order."""
        pb, cid = self.pb, self.cid
        return np.array([pb.getJointState(h.body, h.joint, physicsClientId=cid)[0] * h.scale for h in self.handles])

    def set_joint_positions(self, values) -> None:
        """Teleport every movable joint to ``values`` (J,) with zero velocity."""
        for h, v in zip(self.handles, values, strict=True):
            self.pb.resetJointState(h.body, h.joint, float(v) / h.scale, 0.0, physicsClientId=self.cid)

    def render_state(self) -> tuple[list, list]:
        """All a render reads that the package changes: every body's base pose ``(position,
        orientation xyzw)`` in :attr:`bodies` order and every movable joint's value in PyBullet's own
        units (not :meth:`joint_positions`' metres: the values go back to the bit), in :attr:`handles`
        order. A copy of the scene put in it (:meth:`set_render_state`) renders every pixel alike."""
        pb, cid = self.pb, self.cid
        bases = [pb.getBasePositionAndOrientation(b, physicsClientId=cid) for b in self.bodies]
        joints = [pb.getJointState(h.body, h.joint, physicsClientId=cid)[0] for h in self.handles]
        return bases, joints

    def set_render_state(self, state: tuple[list, list]) -> None:
        """Put this world (the same scene, loaded alike) in ``state`` (:meth:`render_state`), joints at rest."""
        pb, cid = self.pb, self.cid
        bases, joints = state
        for body, (position, orientation) in zip(self.bodies, bases, strict=True):
            pb.resetBasePositionAndOrientation(body, position, orientation, physicsClientId=cid)
        for h, value in zip(self.handles, joints, strict=True):
            pb.resetJointState(h.body, h.joint, value, 0.0, physicsClientId=cid)

    def hold_still(self) -> None:
        """Zero every joint velocity (used after a pull, so the world is at rest when observed)."""
        self.set_joint_positions(self.joint_positions())

    def refresh_collision(self) -> None:
        """Update the broadphase: ray tests see stale bounds after loading, resets and restores."""
        self.pb.performCollisionDetection(physicsClientId=self.cid)

    def step(self, n: int = 1) -> None:
        for _ in range(n):
            self.pb.stepSimulation(physicsClientId=self.cid)

    def save_state(self) -> int:
        """Snapshot of the physics state (≈10 ms); remove constraints made later before restoring."""
        return self.pb.saveState(physicsClientId=self.cid)

    def restore_state(self, state_id: int) -> None:
        """The bodies and joints as saved; contacts not always (:meth:`reload` is exact)."""
        self.pb.restoreState(stateId=state_id, physicsClientId=self.cid)

    def scene_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """(min, max) (3,) world AABB of all bodies (m)."""
        lo, hi = [], []
        for b in self.bodies:
            for link in range(-1, self.pb.getNumJoints(b, physicsClientId=self.cid)):
                a, c = self.pb.getAABB(b, link, physicsClientId=self.cid)
                lo.append(a)
                hi.append(c)
        return np.min(lo, axis=0), np.max(hi, axis=0)

    def reload(self) -> None:
        """The scene as loaded, in a fresh PyBullet client (5–30 ms for an apartment): exactly the
        load state, which :meth:`restore_state` is not. PyBullet's restoreState puts the bodies back
        but keeps the contact manifolds of the steps since the save where the saved state had none;
        the next steps' solver warm-starts from their impulses, so a pull after a restore depended on
        the pulls before it (val apartment 3: by up to 0.34 rad of a door's swing)."""
        self.close()
        self._load()

    def close(self) -> None:
        if self.cid is not None:
            try:
                self.pb.disconnect(physicsClientId=self.cid)
            finally:
                self.cid = None

    def __enter__(self) -> PyBulletWorld:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
