"""Scene scans and object observations built from :func:`houseditto.sim.camera.capture`.

Scene scan viewpoints (chosen to cover rooms with few renders): in every room, eyes on a grid of
``scan_stride_m`` (default 2.0 m; the reference used 0.5 m) at 1.5 m height, 6 yaws each (60° apart,
106° horizontal field of view, so neighbouring views overlap), pitched 20° down with a 90° vertical
field of view: from the floor at the walls up to ~2.3 m wall cabinets at 2 m range. Scenes without
rooms (user ``scene.json``) are scanned from a *survey* ring of 8 eyes around their bounding box at
two heights looking in and, when the survey is rough (a noisy sensor: ``close_roughness_m``), from
*close* eyes placed from what the survey saw: a grid like a room's (``close_stride_m`` apart,
``height_m`` above the survey's floor, ``yaws`` each) over the seen objects' footprint widened by
``close_margin_m``, each eye at least ``close_clearance_m`` from any seen object. That scan is fused
from the close views and the survey's nearest first (:func:`fuse_nearest_first`): a depth camera's
error grows with range², the ring stands 4-6 m from the middle of a large scene, and a close eye
sees far surfaces too, so a surface is kept as its nearest eye saw it, and a farther view's points
only fill what the nearer eyes missed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from houseditto.conventions import VOXEL_SIZE_M, unit
from houseditto.geometry import nn_tree, roughness
from houseditto.sim.camera import (
    Camera,
    SensorNoise,
    capture_views,
    concatenate,
    fuse,
    voxel_downsample,
    voxel_firsts,
)
from houseditto.types import ObjectObservation, PointCloud, ScenePointCloud


@dataclass(frozen=True)
class ScanConfig:
    """Scene scan settings (metres, degrees, pixels; world frame, z up)."""

    stride_m: float = 2.0
    """Spacing of the viewpoint grid in each room (m)."""
    height_m: float = 1.5
    """Eye height above the floor (m)."""
    yaws: int = 6
    """Views per grid point, evenly spaced in yaw."""
    pitch_deg: float = -20.0
    """Camera pitch (deg, negative looks down)."""
    width: int = 640
    """Render width (pixels)."""
    height: int = 480
    """Render height (pixels)."""
    vfov_deg: float = 90.0
    """Vertical field of view (deg)."""
    voxel_m: float = VOXEL_SIZE_M
    """Voxel size the fused cloud is downsampled to (m)."""
    frames: int = 8
    """Depth frames averaged per view by the camera at rest (:func:`~houseditto.sim.camera.capture`;
    0.27 s at 30 fps): independent depth noise shrinks by √frames. No effect on exact renders."""
    fill_m: float = 0.1
    """Scenes without rooms, with the close pass: a point seen from farther than a surface's nearest
    eye is the same surface, seen worse, when a nearer eye's point lies within this (m) of it along its
    own ray (:func:`fuse_nearest_first`): it is dropped; farther from every such point, it fills what
    the nearer eyes missed (a face no close eye sees)."""
    ray_radius_m: float = 0.025
    """... and within this (m) of that ray (a far view's pixel at 4 m; a depth camera errs along its
    rays, so a wider ball would also take the side faces a nearer eye missed beside its surface)."""
    stray_m: float = 0.05
    """... and a round's point with fewer than ``stray_neighbours`` others of the round it joins within
    this (m) is a stray (a far point that erred past ``fill_m``; a face has neighbours a pixel apart:
    3 cm at 4 m). On the validation source's scene_08 at ``depth-5mm`` the strays were 4.9% of the
    fused scan's points farther than 5 cm from every exact surface; dropped, 0.4%, and 99.3% of the
    exact surfaces still have a point within 2.5 cm (99.5% with them)."""
    stray_neighbours: int = 2
    """See ``stray_m``."""
    range_ratio: float = 1.25
    """:func:`fuse_nearest_first` takes the points in rounds of range to their eye, each round reaching
    this many times farther than the last (a depth camera's error grows with range², so a round's
    points err up to 1.6 times as much as its nearest)."""
    close_roughness_m: float = 0.002
    """Scenes without rooms: the close pass is taken when the survey's roughness
    (:func:`~houseditto.geometry.roughness`) exceeds this (m): smoother, the far views are as good as near ones
    (exact renders: 0; on the validation source the lightest sensor model of the noise study, ``depth-2mm``, gives
    1.4-12 mm). Walking a robot to the close eyes costs minutes; rendering them costs seconds."""
    roughness_neighbours: int = 12
    """Neighbours of each point's plane in :func:`~houseditto.geometry.roughness`."""
    roughness_samples: int = 5000
    """Most points (evenly spaced) :func:`~houseditto.geometry.roughness` measures."""
    close_stride_m: float = 1.0
    """Scenes without rooms: spacing (m) of the close eyes' grid (finer than a room's: free-standing
    objects are seen from every side)."""
    close_margin_m: float = 1.0
    """Scenes without rooms: the close eyes' grid covers the survey's objects widened by this (m)."""
    close_clearance_m: float = 0.5
    """Scenes without rooms: a close eye stands at least this far (m, horizontally) from every obstacle
    column (:func:`close_viewpoints`)."""
    close_top_m: float = 0.5
    """Points up to this far (m) above the eye height are obstacles to a close eye."""
    floor_band_m: float = 0.15
    """Survey points within this (m) above its floor level are floor, no obstacle to a close eye."""
    obstacle_cell_m: float = 0.1
    """Cell (m) of the survey's height histogram (its floor) and of the obstacle columns."""
    obstacle_min_points: int = 10
    """A column is an obstacle to a close eye when it holds at least this many survey points."""


TRAINING_SCAN = ScanConfig(width=320, height=240, voxel_m=0.025)
"""How every training scan was taken (320×240 renders, 2.5 cm voxels): data collection, the
verifier's data and ``houseditto run`` all scan this way, so the networks see what they learnt on."""

SCAN_PRESETS = {"default": ScanConfig(), "training-scan": TRAINING_SCAN}
"""Named scan settings: ``default`` (640×480, 1.5 cm; ``houseditto scan``) and ``training-scan``."""


@dataclass(frozen=True)
class ObserveConfig:
    """Object observation: three cameras around a hotspot, fused and cropped (m, deg, pixels; world frame)."""

    distance_m: float = 0.75
    """Camera distance from the hotspot (m)."""
    spread_deg: float = 40.0
    """The left and right cameras sit this far in yaw from the front one (deg)."""
    elevation_m: float = 0.3
    """The cameras are raised by this per ``distance_m`` in front of a vertical surface (m)."""
    crop_m: float = 0.75
    """Half-size of the cube around the hotspot the fused cloud is cropped to (m)."""
    width: int = 320
    """Render width (pixels)."""
    height: int = 240
    """Render height (pixels)."""
    vfov_deg: float = 75.0
    """Vertical field of view (deg)."""
    voxel_m: float = 0.01
    """Voxel size of the fused observation cloud (m)."""
    frames: int = 8
    """Depth frames averaged per view by the camera at rest (:func:`~houseditto.sim.camera.capture`;
    0.27 s at 30 fps): independent depth noise shrinks by √frames. No effect on exact renders."""


def _grid_cameras(eyes: np.ndarray, cfg: ScanConfig) -> list[Camera]:
    """``cfg.yaws`` cameras at each eye (E, 3), evenly spaced in yaw, pitched ``pitch_deg``."""
    pitch = np.deg2rad(cfg.pitch_deg)
    cams = []
    for eye in eyes:
        for yaw in np.arange(cfg.yaws) * 2 * np.pi / cfg.yaws:
            d = np.array([np.cos(yaw) * np.cos(pitch), np.sin(yaw) * np.cos(pitch), np.sin(pitch)])
            cams.append(Camera(tuple(eye), tuple(eye + d), cfg.width, cfg.height, cfg.vfov_deg))
    return cams


def close_viewpoints(survey: np.ndarray, cfg: ScanConfig = ScanConfig()) -> list[Camera]:
    """Close cameras (module docstring) from the survey's points (N, 3); [] when no eye is free.

    The floor is the survey's most populated ``obstacle_cell_m`` height bin (the largest horizontal
    surface, wherever noise scatters the rest); obstacles are the ``obstacle_cell_m`` columns holding
    at least ``obstacle_min_points`` points from ``floor_band_m`` above it to ``close_top_m`` above the
    eyes (a few points scattered by depth noise block nothing)."""
    if len(survey) == 0:
        return []
    from scipy.spatial import cKDTree

    z = survey[:, 2]
    bins = np.floor((z - z.min()) / cfg.obstacle_cell_m).astype(np.int64)
    floor = z.min() + (np.bincount(bins).argmax() + 0.5) * cfg.obstacle_cell_m
    height = floor + cfg.height_m
    band = survey[(z > floor + cfg.floor_band_m) & (z < height + cfg.close_top_m), :2]
    cells, counts = np.unique(np.floor(band / cfg.obstacle_cell_m).astype(np.int64), axis=0, return_counts=True)
    occupied = (cells[counts >= cfg.obstacle_min_points] + 0.5) * cfg.obstacle_cell_m
    if len(occupied) == 0:
        return []
    lo, hi = occupied.min(axis=0) - cfg.close_margin_m, occupied.max(axis=0) + cfg.close_margin_m
    xs, ys = _grid_1d(lo[0], hi[0], cfg.close_stride_m), _grid_1d(lo[1], hi[1], cfg.close_stride_m)
    grid = np.array([(x, y) for x in xs for y in ys])
    free = cKDTree(occupied).query(grid)[0] >= cfg.close_clearance_m
    eyes = np.column_stack([grid[free], np.full(int(free.sum()), height)])
    return _grid_cameras(eyes, cfg)


def scan_viewpoints(world, cfg: ScanConfig = ScanConfig()) -> list[Camera]:
    """Cameras covering the scene: a grid in every room, or, without rooms, the survey ring (see module
    docstring; the close eyes follow from what the ring saw, :func:`close_viewpoints`)."""
    rooms = world.scene.meta.get("rooms") or []
    cams = []
    if rooms:
        for r in rooms:
            xs = _grid_1d(r["x0"], r["x1"], cfg.stride_m)
            ys = _grid_1d(r["y0"], r["y1"], cfg.stride_m)
            cams += _grid_cameras(np.array([(x, y, cfg.height_m) for x in xs for y in ys]), cfg)
    else:
        lo, hi = world.scene_bounds()
        centre = (lo + hi) / 2.0
        radius = float(np.linalg.norm((hi - lo)[:2]) / 2.0 + 1.2)
        for h in (max(hi[2], 0.5) * 0.5 + 0.3, max(hi[2], 0.5) + 0.8):
            for a in np.arange(8) * np.pi / 4:
                eye = np.array([centre[0] + radius * np.cos(a), centre[1] + radius * np.sin(a), h])
                target = np.array([centre[0], centre[1], centre[2]])
                cams.append(Camera(tuple(eye), tuple(target), cfg.width, cfg.height, 60.0))
    return cams


def _grid_1d(a: float, b: float, stride: float) -> np.ndarray:
    n = max(1, int(np.floor((b - a) / stride + 0.5)))
    return a + (np.arange(n) + 0.5) * (b - a) / n


def scan_scene(world, cfg: ScanConfig = ScanConfig(), noise: SensorNoise | None = None, seed: int = 0,
               progress: bool = False) -> ScenePointCloud:
    """Render every viewpoint and fuse into one voxel-downsampled world-frame cloud."""
    rng = np.random.default_rng(seed)
    cams = scan_viewpoints(world, cfg)
    views = _capture_progress(world, cams, noise, rng, cfg.frames, "scan", progress)
    renders = len(cams)
    if not world.scene.meta.get("rooms"):
        survey = fuse(views, cfg.voxel_m)
        rough = roughness(survey.xyz, cfg.roughness_neighbours, cfg.roughness_samples) > cfg.close_roughness_m
        close = close_viewpoints(survey.xyz, cfg) if rough else []
        if close:
            views += _capture_progress(world, close, noise, rng, cfg.frames, "scan (close)", progress)
            cams, renders = cams + close, renders + len(close)
            views = [fuse_nearest_first(views, [c.eye for c in cams], cfg)]
    fused = fuse(views, cfg.voxel_m)
    meta = {"viewpoints": [list(c.eye) for c in cams], "voxel_m": cfg.voxel_m, "renders": renders,
            "resolution": [cfg.width, cfg.height], "noise": None if noise is None else vars(noise),
            "scene": world.scene.name}
    return ScenePointCloud(fused.xyz, fused.rgb, fused.truth, meta)


def _capture_progress(world, cams: list[Camera], noise, rng, frames: int, desc: str, progress: bool) -> list:
    """:func:`~houseditto.sim.camera.capture_views` of ``cams``, a progress bar ``desc`` counting the views."""
    from tqdm import tqdm

    with tqdm(total=len(cams), desc=desc, unit="view", disable=not progress) as bar:
        return capture_views(world, cams, noise, rng, frames, bar)


def fuse_nearest_first(views: list[PointCloud], eyes: list, cfg: ScanConfig) -> PointCloud:
    """One voxel-downsampled cloud of ``views`` (world frame) seen from ``eyes`` (one (3,) m each)
    that keeps every surface as its nearest eye saw it (a depth camera's error grows with range²).

    The points go in rounds of range to their eye (each round ``range_ratio`` times farther than the
    last; every view first thinned to ``voxel_m``). A round's points, thinned to ``voxel_m`` (the
    nearest point of each voxel), are dropped where a point kept from the nearer rounds lies within
    ``ray_radius_m`` of their ray and within ``fill_m`` of them along it: the same surface, seen
    worse. The rest join the cloud (a face no nearer eye saw), but for strays: those with fewer than
    ``stray_neighbours`` others of their round within ``stray_m``."""
    from scipy.spatial import cKDTree

    views = [v.subset(voxel_firsts(v.xyz, cfg.voxel_m)) if len(v) else v for v in views]
    cloud = concatenate(views)
    if len(cloud) == 0:
        return cloud
    eye = np.concatenate([np.repeat(np.asarray(e, np.float64)[None], len(v), axis=0)
                          for v, e in zip(views, eyes) if len(v)])
    ray = cloud.xyz.astype(np.float64) - eye
    reach = np.maximum(np.linalg.norm(ray, axis=1), 1e-6)
    ray /= reach[:, None]
    order = np.argsort(reach, kind="stable")
    rounds = np.floor(np.log(reach[order] / reach[order[0]]) / np.log(cfg.range_ratio)).astype(int)
    steps = np.arange(-cfg.fill_m, cfg.fill_m + 1e-9, cfg.ray_radius_m)
    steps = steps[np.argsort(np.abs(steps), kind="stable")]  # the surface itself first: most stop there
    kept: list[np.ndarray] = []
    for r in np.unique(rounds):
        idx = order[rounds == r]
        idx = idx[voxel_firsts(cloud.xyz[idx], cfg.voxel_m)]
        if kept:
            tree = nn_tree(cloud.xyz[np.concatenate(kept)])  # distances only: pykdtree's are SciPy's
            gap = tree.query(cloud.xyz[idx], distance_upper_bound=cfg.fill_m + cfg.ray_radius_m)[0]
            same = gap <= cfg.ray_radius_m  # on a kept surface
            todo = np.flatnonzero(np.isfinite(gap) & ~same)  # near one: probe along the ray (farther: a new face)
            for t in steps[1:]:
                at = idx[todo]
                hit = np.isfinite(tree.query(cloud.xyz[at] + t * ray[at], distance_upper_bound=cfg.ray_radius_m)[0])
                same[todo[hit]] = True
                todo = todo[~hit]
            idx = idx[~same]
        if len(idx):  # a stray: a far view's point that erred past fill_m, alone in free space
            support = cKDTree(cloud.xyz[idx]).query_ball_point(cloud.xyz[idx], cfg.stray_m, return_length=True)
            idx = idx[support > cfg.stray_neighbours]  # itself and at least stray_neighbours others
        kept.append(idx)
    return voxel_downsample(cloud.subset(np.concatenate(kept)), cfg.voxel_m)


def observation_cameras(centre, normal, cfg: ObserveConfig = ObserveConfig()) -> list[Camera]:
    """Front / left / right cameras looking at ``centre`` (3,) m from the side ``normal`` points to."""
    centre = np.asarray(centre, dtype=np.float64)
    n = unit(normal)
    horiz = np.array([n[0], n[1], 0.0])
    if np.linalg.norm(horiz) < 0.3:  # an upward-facing surface (a lid): look from above and in front
        horiz = np.array([1.0, 0.0, 0.0]) if np.linalg.norm(horiz) < 1e-6 else horiz
        base = unit(unit(horiz) + 1.5 * np.sign(n[2] + 1e-9) * np.array([0.0, 0.0, 1.0]))
    else:
        base = unit(unit(horiz) + np.array([0.0, 0.0, cfg.elevation_m / cfg.distance_m]))
    cams = []
    for a in (0.0, np.deg2rad(cfg.spread_deg), -np.deg2rad(cfg.spread_deg)):
        c, s = np.cos(a), np.sin(a)
        d = np.array([c * base[0] - s * base[1], s * base[0] + c * base[1], base[2]])
        eye = centre + cfg.distance_m * d
        cams.append(Camera(tuple(eye), tuple(centre), cfg.width, cfg.height, cfg.vfov_deg, near=0.02))
    return cams


def observe_object(world, centre, normal, cfg: ObserveConfig = ObserveConfig(),
                   noise: SensorNoise | None = None, seed: int = 0) -> ObjectObservation:
    """Fused, cropped partial cloud around a hotspot (world frame)."""
    rng = np.random.default_rng(seed)
    cams = observation_cameras(centre, normal, cfg)
    fused = fuse(capture_views(world, cams, noise, rng, cfg.frames), cfg.voxel_m)
    keep = np.all(np.abs(fused.xyz - np.asarray(centre, dtype=np.float32)) <= cfg.crop_m, axis=1)
    cloud = fused.subset(np.nonzero(keep)[0])
    cloud.meta = {"crop_half_extent_m": cfg.crop_m, "voxel_m": cfg.voxel_m}
    return ObjectObservation(PointCloud(cloud.xyz, cloud.rgb, cloud.truth, cloud.meta),
                             np.asarray(centre, dtype=np.float64), np.array([c.eye for c in cams]))
