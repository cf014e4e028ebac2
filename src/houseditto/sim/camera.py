"""Pinhole RGB-D + segmentation rendering (PyBullet TinyRenderer), back-projection, fusion.

Camera frame: PyBullet/OpenGL view matrix built from (eye, target, up), world frame metres.
Pixel convention (measured, see ``PYBULLET_NOTES.md``): with PyBullet's column-major matrices,
TinyRenderer's pixel (row, col) un-projects exactly with ``u = col + 0.0``, ``v = row + 1.0``;
NDC ``x = 2u/W − 1``, ``y = 1 − 2v/H``, ``z = 2·depth − 1`` through ``inv(P @ V)``.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from houseditto.conventions import VOXEL_SIZE_M
from houseditto.types import PointCloud, PointTruth

PIXEL_OFFSET_U = 0.0
PIXEL_OFFSET_V = 1.0


@dataclass(frozen=True)
class Camera:
    """A pinhole camera: ``eye``/``target`` (3,) m world frame, ``vfov_deg`` vertical field of view."""

    eye: tuple[float, float, float]
    """Camera centre (m, world frame)."""
    target: tuple[float, float, float]
    """The point the optical axis passes through (m, world frame)."""
    width: int = 640
    """Image width (pixels)."""
    height: int = 480
    """Image height (pixels)."""
    vfov_deg: float = 90.0
    """Vertical field of view (deg)."""
    near: float = 0.05
    """Near clipping distance (m)."""
    far: float = 20.0
    """Far clipping distance (m); depth at or beyond it counts as no return."""
    up: tuple[float, float, float] = (0.0, 0.0, 1.0)
    """World direction that appears up in the image (unit, world frame)."""

    def matrices(self, pb) -> tuple[list, list]:
        view = pb.computeViewMatrix(list(self.eye), list(self.target), list(self.up))
        proj = pb.computeProjectionMatrixFOV(self.vfov_deg, self.width / self.height, self.near, self.far)
        return view, proj


POSE_KEY_M = 0.001
"""Viewpoints whose eye and target agree to this (m) are the same viewpoint for a repeatable pose error."""


@dataclass(frozen=True)
class SensorNoise:
    """Optional sensor model: Gaussian depth noise along the ray (σ, m, grows with range²/1 m²),
    a fraction of missing pixels, and a small camera pose error (translation σ m, rotation σ deg)."""

    depth_sigma_m: float = 0.003
    """Depth noise σ along the ray at 1 m range (m); it grows with range²."""
    missing_fraction: float = 0.05
    """Fraction of pixels dropped at random (no return)."""
    pose_sigma_m: float = 0.002
    """Camera position error σ per axis (m, world frame)."""
    pose_sigma_deg: float = 0.2
    """Camera orientation error σ (deg)."""
    pose_repeatable: bool = True
    """The pose error is the camera's calibration error: a function of where the camera is (its eye
    and target, to the millimetre) and of ``pose_seed``, so a robot that looks again from where it
    looked — before and after a pull — sees the same shift, and different viewpoints see different
    ones. False: a fresh error at every capture (a robot whose every look is localised anew)."""
    pose_seed: int = 0
    """Seed of the repeatable pose errors (one calibration of the camera)."""


_EXACT = {"depth_sigma_m": 0.0, "missing_fraction": 0.0, "pose_sigma_m": 0.0, "pose_sigma_deg": 0.0}
NOISE_MODELS: dict[str, SensorNoise] = {
    "default": SensorNoise(),
    "depth-2mm": SensorNoise(**{**_EXACT, "depth_sigma_m": 0.002}),
    "depth-5mm": SensorNoise(**{**_EXACT, "depth_sigma_m": 0.005}),
    "depth-10mm": SensorNoise(**{**_EXACT, "depth_sigma_m": 0.010}),
    "dropped-10pct": SensorNoise(**{**_EXACT, "missing_fraction": 0.10}),
    "pose-1cm-1deg": SensorNoise(**{**_EXACT, "pose_sigma_m": 0.01, "pose_sigma_deg": 1.0}),
    "pose-jitter-1cm-1deg": SensorNoise(**{**_EXACT, "pose_sigma_m": 0.01, "pose_sigma_deg": 1.0,
                                           "pose_repeatable": False}),
}
"""Named sensor models (``houseditto run --noise NAME``, ``eval --noise NAME``): ``default`` mixes a
little of every error; the others are one error each, at the strengths of the noise study
(``benchmarks/noise.py``). ``pose-1cm-1deg`` is a calibration error (the same for the same
viewpoint); ``pose-jitter-1cm-1deg`` the same size drawn afresh at every capture."""


def noise_model(name: str) -> SensorNoise | None:
    """The sensor model called ``name`` (:data:`NOISE_MODELS`; ``""``: exact renders, None)."""
    if not name:
        return None
    if name not in NOISE_MODELS:
        raise ValueError(f"unknown sensor model {name!r}; choose from {', '.join(NOISE_MODELS)}")
    return NOISE_MODELS[name]


def render(world, cam: Camera) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Render ``cam``: rgb (H, W, 3) uint8, depth buffer (H, W) float32 in [0, 1], seg (H, W) int32."""
    pb = world.pb
    view, proj = cam.matrices(pb)
    _, _, rgba, depth, seg = pb.getCameraImage(
        cam.width, cam.height, view, proj, renderer=pb.ER_TINY_RENDERER,
        flags=pb.ER_SEGMENTATION_MASK_OBJECT_AND_LINKINDEX, physicsClientId=world.cid)
    rgba = np.asarray(rgba, dtype=np.uint8).reshape(cam.height, cam.width, 4)
    depth = np.asarray(depth, dtype=np.float32).reshape(cam.height, cam.width)
    seg = np.asarray(seg, dtype=np.int64).reshape(cam.height, cam.width)
    return rgba[..., :3], depth, seg.astype(np.int32)


def backproject(cam: Camera, depth: np.ndarray, pb, mask=None) -> np.ndarray:
    """World-frame points (M, 3) float64 of the pixels where ``mask`` (H, W) is true."""
    view, proj = cam.matrices(pb)
    v_m = np.reshape(view, (4, 4), order="F")
    p_m = np.reshape(proj, (4, 4), order="F")
    inv = np.linalg.inv(p_m @ v_m)
    rows, cols = np.nonzero(mask if mask is not None else np.ones_like(depth, dtype=bool))
    u = cols + PIXEL_OFFSET_U
    v = rows + PIXEL_OFFSET_V
    ndc = np.stack([2.0 * u / cam.width - 1.0, 1.0 - 2.0 * v / cam.height,
                    2.0 * depth[rows, cols].astype(np.float64) - 1.0, np.ones(len(rows))], axis=1)
    h = ndc @ inv.T
    return h[:, :3] / h[:, 3:4]


def views_side_by_side(world) -> int:
    """How many views :func:`render_views` renders at once for ``world``: 1 without a side renderer."""
    return 1 if world.side_renderer is None else world.side_renderer.side_by_side


def render_views(world, cams: list[Camera]) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """:func:`render` of each of ``cams``, in order: side by side in other processes when ``world`` has a
    :class:`~houseditto.sim.side_render.SideRenderer` (``world.side_renderer``), with the same images."""
    renderer = world.side_renderer
    if renderer is None:
        return [render(world, cam) for cam in cams]
    return renderer.render(world, cams)


def capture(world, cam: Camera, noise: SensorNoise | None = None,
            rng: np.random.Generator | None = None, frames: int = 1, image=None) -> PointCloud:
    """One view as a world-frame cloud with per-point truth (object, movable part).

    ``frames``: depth frames the camera, at rest, averages per pixel (a temporal filter): the sensor
    model's independent depth noise shrinks by √frames, a pixel is missing only when every frame
    missed it, and the pose error (one per view) stays. ``image``: the view's :func:`render`, when
    already made (else it is rendered now)."""
    rgb, depth, seg = render(world, cam) if image is None else image
    hit = (seg >= 0) & (depth < 0.9999)
    if noise is not None:
        rng = rng or np.random.default_rng(0)
        hit &= rng.random(hit.shape) >= noise.missing_fraction ** frames
    xyz = backproject(cam, depth, world.pb, hit)
    if noise is not None and len(xyz):
        averaged = replace(noise, depth_sigma_m=noise.depth_sigma_m / np.sqrt(frames))
        xyz = _apply_noise(xyz, cam, averaged, rng)
    obj, part = world.labels(seg[hit])
    return PointCloud(xyz, rgb[hit].astype(np.float32) / 255.0, PointTruth(obj, part, world.joints))


def capture_views(world, cams: list[Camera], noise: SensorNoise | None = None,
                  rng: np.random.Generator | None = None, frames: int = 1, bar=None) -> list[PointCloud]:
    """:func:`capture` of each of ``cams``, in order (the sensor model's draws too), the views rendered
    by :func:`render_views` a batch at a time (as many as the world's renderer renders side by side);
    ``bar``: a progress bar (``tqdm``) advanced by each batch's views."""
    batch = views_side_by_side(world)
    clouds = []
    for i in range(0, len(cams), batch):
        views = cams[i:i + batch]
        clouds += [capture(world, cam, noise, rng, frames, image)
                   for cam, image in zip(views, render_views(world, views))]
        if bar is not None:
            bar.update(len(views))
    return clouds


def _apply_noise(xyz, cam: Camera, noise: SensorNoise, rng) -> np.ndarray:
    """``xyz`` (N, 3) seen by ``cam`` through ``noise``: depth noise along each ray from ``rng``, then
    the view's pose error (:func:`pose_error`)."""
    from scipy.spatial.transform import Rotation

    eye = np.asarray(cam.eye, dtype=np.float64)
    ray = xyz - eye
    rng_m = np.linalg.norm(ray, axis=1, keepdims=True)
    sigma = noise.depth_sigma_m * np.maximum(rng_m, 0.3) ** 2
    xyz = xyz + ray / np.maximum(rng_m, 1e-9) * rng.normal(0.0, 1.0, (len(xyz), 1)) * sigma
    rotvec, shift = pose_error(cam, noise, rng)
    return (xyz - eye) @ Rotation.from_rotvec(rotvec).as_matrix().T + eye + shift


def pose_error(cam: Camera, noise: SensorNoise, rng) -> tuple[np.ndarray, np.ndarray]:
    """The view's pose error: a rotation vector (3,) rad about the eye and a shift (3,) m. With
    ``noise.pose_repeatable`` it is drawn from ``noise.pose_seed`` and the camera's eye and target in
    whole millimetres (the same viewpoint, the same error), else from ``rng``."""
    if noise.pose_repeatable:
        where = np.round(np.concatenate([cam.eye, cam.target]) / POSE_KEY_M).astype(np.int64)
        rng = np.random.default_rng([noise.pose_seed, *(where & ((1 << 62) - 1)).tolist()])
    rotvec = np.deg2rad(noise.pose_sigma_deg) * rng.normal(0.0, 1.0, 3)
    return rotvec, rng.normal(0.0, noise.pose_sigma_m, 3)


def voxel_downsample(cloud: PointCloud, voxel_m: float = VOXEL_SIZE_M) -> PointCloud:
    """Keep one point per ``voxel_m`` cube: the first point of the voxel in input order.

    Keeping a real point (not a voxel mean) avoids blending across the gap between a door and its
    carcass, and keeps labels consistent with coordinates.
    """
    if len(cloud) == 0:
        return cloud
    return cloud.subset(voxel_firsts(cloud.xyz, voxel_m))


def voxel_firsts(xyz: np.ndarray, voxel_m: float) -> np.ndarray:
    """Indices (ascending) of the first point of each ``voxel_m`` cube among ``xyz`` (N ≥ 1, 3)."""
    keys = np.floor(xyz / voxel_m).astype(np.int64)
    keys -= keys.min(axis=0)
    dims = keys.max(axis=0) + 1
    flat = (keys[:, 0] * dims[1] + keys[:, 1]) * dims[2] + keys[:, 2]
    _, first = np.unique(flat, return_index=True)
    return np.sort(first)


def concatenate(clouds: list[PointCloud]) -> PointCloud:
    """World-frame clouds as one, in order (an empty cloud when none holds a point)."""
    clouds = [c for c in clouds if len(c)]
    if not clouds:
        return PointCloud(np.zeros((0, 3)), np.zeros((0, 3)), PointTruth(np.zeros(0, np.int32),
                                                                        np.zeros(0, np.int32)))
    xyz = np.concatenate([c.xyz for c in clouds])
    rgb = np.concatenate([c.rgb for c in clouds])
    truth = None
    if all(c.truth is not None for c in clouds):
        truth = PointTruth(np.concatenate([c.truth.object_index for c in clouds]),
                           np.concatenate([c.truth.part_index for c in clouds]), clouds[0].truth.joints)
    return PointCloud(xyz, rgb, truth)


def fuse(clouds: list[PointCloud], voxel_m: float = VOXEL_SIZE_M) -> PointCloud:
    """Concatenate world-frame clouds and voxel-downsample them."""
    return voxel_downsample(concatenate(clouds), voxel_m)
