"""A second look at each hotspot: a local classifier on the scan around it, in the hotspot's frame.

The scene-wide affordance net sees 1.5 m blocks thinned to 2048 points (~5 cm apart): enough to find
fronts, too coarse to tell a sliding wardrobe's fixed panel (2.5 cm behind the sliding one) from the
sliding one, or a counter's seamless front from a cabinet door. The verifier looks again at every
candidate hotspot with a small window of the scan at full density, and scores whether pulling there
moves a part; it was trained on the affordance net's own hotspots and their pull outcomes
(:mod:`houseditto.data.verifier_data`).

Hotspot frame: origin at the hotspot, +x the horizontal part of its surface normal (out of the
surface; for an upward-facing surface, towards the nearest camera), +z world up, +y = z × x. The
window: |y|, |z| ≤ ``half_m``, x in ``depth_m``. Crop layout (P, 7) float32: x, y, z in the hotspot
frame (m), rgb in [0, 1], height above the floor (m).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from houseditto.pipeline.hotspots import NMSConfig

CROP_CHANNELS = 7


@dataclass(frozen=True)
class CropConfig:
    """The window around a hotspot (m, hotspot frame) and the points drawn from it. ``voxel_m`` and
    ``n_points`` are the verifier's own (its checkpoint's training config,
    :class:`~houseditto.models.verifier.VerifierInputs`) unless set here."""

    half_m: float = 0.5
    """Half-extent of the window along the frame's y and z (m)."""
    depth_m: tuple[float, float] = (-0.4, 0.25)
    """Extent of the window along the frame's x, behind (negative) and in front of the surface (m)."""
    n_points: int | None = None
    """Points drawn from each window; ``None``: the verifier's training count."""
    voxel_m: float | None = None
    """The scan is thinned to this first (m), so that a denser scan, e.g. a user's, looks the same;
    ``None``: the verifier's training voxel."""
    facing_up_below: float = 0.3
    """A hotspot whose normal has a horizontal part shorter than this faces up or down; its frame's
    +x then points to the nearest camera."""

    def for_model(self, model=None) -> CropConfig:
        """This config with ``n_points`` and ``voxel_m`` filled from ``model.inputs`` (a fresh
        :class:`~houseditto.models.verifier.VerifierInputs` when there is no model or it has none)."""
        inputs = getattr(model, "inputs", None)
        if inputs is None:
            from houseditto.models.verifier import VerifierInputs

            inputs = VerifierInputs()
        return replace(self, n_points=self.n_points or inputs.n_points, voxel_m=self.voxel_m or inputs.voxel_m)


@dataclass(frozen=True)
class VerifyConfig:
    """The second look at the affordance map's hotspots."""

    candidates: int = 400
    """Affordance NMS hotspots looked at again (at least the NMS's ``max_hotspots``: the system's
    loop looks at all its 1000)."""
    min_score: float = 0.5
    """Kept are the candidates the verifier scores at least this, best first, at most the NMS's ``max_hotspots``."""
    crop: CropConfig = field(default_factory=CropConfig)
    """The window each candidate is seen through."""
    batch_size: int = 8
    """Windows per network call. A window's features are the same at any batch size (tested); on the
    demo apartment's 400 candidates (the shipped verifier) the pass took 2.75-3.06 s at 8 against
    2.91-3.59 s at 32 on two threads of the 2-core machine, 4.40-4.48 against 4.58-5.51 s on one
    (interleaved in one process, 2026-12-25)."""
    seed: int = 0
    """Seed of the point sampling within the windows."""


def hotspot_frame(point: np.ndarray, normal: np.ndarray, eyes: np.ndarray,
                  cfg: CropConfig = CropConfig()) -> np.ndarray:
    """(3, 3) rotation whose rows are the hotspot frame's x, y, z axes in world coordinates."""
    x = np.array([normal[0], normal[1], 0.0], np.float64)
    if np.linalg.norm(x) < cfg.facing_up_below:  # facing up or down: look from the nearest camera's side
        near = eyes[np.argmin(np.linalg.norm(eyes - point, axis=1))] if len(eyes) else point + np.array([1.0, 0, 0])
        x = np.array([near[0] - point[0], near[1] - point[1], 0.0])
        if np.linalg.norm(x) < 1e-6:
            x = np.array([1.0, 0.0, 0.0])
    x /= np.linalg.norm(x)
    z = np.array([0.0, 0.0, 1.0])
    return np.stack([x, np.cross(z, x), z])


def crop_hotspot(tree, xyz: np.ndarray, rgb: np.ndarray, point: np.ndarray, normal: np.ndarray,
                 eyes: np.ndarray, cfg: CropConfig) -> np.ndarray:
    """(M, 7) float32: every scan point in the hotspot's window (``tree``: a cKDTree of ``xyz``)."""
    reach = float(np.linalg.norm([cfg.half_m, cfg.half_m, max(abs(d) for d in cfg.depth_m)]))
    near = np.asarray(tree.query_ball_point(point, reach), np.int64)
    rot = hotspot_frame(np.asarray(point, np.float64), np.asarray(normal, np.float64), eyes, cfg)
    local = (xyz[near] - point) @ rot.T
    inside = ((local[:, 0] >= cfg.depth_m[0]) & (local[:, 0] <= cfg.depth_m[1])
              & (np.abs(local[:, 1]) <= cfg.half_m) & (np.abs(local[:, 2]) <= cfg.half_m))
    near, local = near[inside], local[inside]
    return np.concatenate([local, rgb[near], xyz[near, 2:]], 1).astype(np.float32)


def sample_crop(crop: np.ndarray, n_points: int, rng: np.random.Generator) -> np.ndarray:
    """(n_points, 7): a random subset of the crop (with repeats when it has fewer points)."""
    if len(crop) == 0:
        return np.zeros((n_points, CROP_CHANNELS), np.float32)
    return crop[rng.choice(len(crop), n_points, replace=len(crop) < n_points)]


class ScanWindows:
    """A scan thinned to the verifier's voxel (``cfg.voxel_m``) once, with its KD-tree: every window
    (:func:`crop_hotspot`) of a scene is cut from it, at training and at run time alike."""

    def __init__(self, xyz: np.ndarray, rgb: np.ndarray, eyes: np.ndarray, cfg: CropConfig):
        from scipy.spatial import cKDTree

        from houseditto.sim.camera import voxel_downsample
        from houseditto.types import PointCloud

        self.cfg, self.eyes = cfg.for_model(), eyes
        vox = voxel_downsample(PointCloud(xyz, rgb), self.cfg.voxel_m)
        self.xyz, self.rgb, self.tree = vox.xyz, vox.rgb, cKDTree(vox.xyz)

    def __call__(self, hotspots) -> list:
        """Every point of each hotspot's window."""
        return [crop_hotspot(self.tree, self.xyz, self.rgb, h.point, h.normal, self.eyes, self.cfg) for h in hotspots]


def hotspot_windows(xyz: np.ndarray, rgb: np.ndarray, hotspots, eyes: np.ndarray, cfg: CropConfig) -> list:
    """Every point of each hotspot's window (:func:`crop_hotspot`), the scan first thinned to
    ``cfg.voxel_m`` (:class:`ScanWindows`)."""
    return ScanWindows(xyz, rgb, eyes, cfg)(hotspots)


def verifier_inputs(windows: ScanWindows, hotspots, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Network inputs for ``hotspots``: crops (H, n_points, 7) and the normals' z in the frame (H,)."""
    n_points = windows.cfg.n_points
    rng = np.random.default_rng(seed)
    crops = [sample_crop(c, n_points, rng) for c in windows(hotspots)]
    crops = np.stack(crops) if crops else np.zeros((0, n_points, CROP_CHANNELS), np.float32)
    return crops, np.array([h.normal[2] for h in hotspots], np.float32)


def verifier_windows(model, xyz: np.ndarray, rgb: np.ndarray, eyes: np.ndarray,
                     cfg: VerifyConfig = VerifyConfig()) -> ScanWindows:
    """The windows ``model`` sees of a scan (its training voxel and point count unless ``cfg`` sets them)."""
    return ScanWindows(xyz, rgb, eyes, cfg.crop.for_model(model))


def verifier_features(model, windows: ScanWindows, hotspots, cfg: VerifyConfig = VerifyConfig()
                      ) -> tuple[np.ndarray, np.ndarray]:
    """One pass of the verifier over ``hotspots``' windows: (H,) probability that pulling there moves
    a part, and (H, D) the features it decided on (:meth:`HotspotVerifier.embed`, what the test-time
    adaptation compares hotspots by)."""
    import torch

    crops, nz = verifier_inputs(windows, hotspots, cfg.seed)
    model.eval()
    feats = []
    with torch.inference_mode():
        for i in range(0, len(crops), cfg.batch_size):
            feats.append(model.embed(torch.from_numpy(crops[i:i + cfg.batch_size]),
                                     torch.from_numpy(nz[i:i + cfg.batch_size])))
        feats = torch.cat(feats) if feats else torch.zeros((0, 1))
        probs = torch.sigmoid(model.classify(feats)) if len(feats) else torch.zeros(0)
    return probs.numpy().astype(np.float32), feats.numpy().astype(np.float32)


def verify_scores(model, xyz: np.ndarray, rgb: np.ndarray, hotspots, eyes: np.ndarray,
                  cfg: VerifyConfig = VerifyConfig()) -> np.ndarray:
    """(H,) probability, per hotspot, that pulling there moves a part (the verifier's second look);
    the window's unset fields are the model's (:meth:`CropConfig.for_model`)."""
    return verifier_features(model, verifier_windows(model, xyz, rgb, eyes, cfg), hotspots, cfg)[0]


def verified_hotspots(model, xyz: np.ndarray, rgb: np.ndarray, candidates, eyes: np.ndarray,
                      cfg: VerifyConfig = VerifyConfig(), max_hotspots: int = NMSConfig.max_hotspots) -> list:
    """The candidates the verifier keeps (score ≥ ``min_score``), best first, each carrying the
    verifier's score; at most ``max_hotspots``."""
    scores = verify_scores(model, xyz, rgb, candidates, eyes, cfg)
    order = np.argsort(-scores, kind="stable")
    return [replace(candidates[i], score=float(scores[i])) for i in order if scores[i] >= cfg.min_score][:max_hotspots]


def find_verified_hotspots(verifier, xyz: np.ndarray, rgb: np.ndarray, scores: np.ndarray, eyes: np.ndarray,
                           nms, cfg: VerifyConfig = VerifyConfig()) -> list:
    """Point NMS on the affordance map for ``cfg.candidates`` candidates, then the verifier's second
    look keeps at most ``nms.max_hotspots`` of them (their ``score`` is then the verifier's)."""
    from houseditto.pipeline.hotspots import find_hotspots

    candidates = find_hotspots(xyz, scores, eyes, replace(nms, max_hotspots=max(cfg.candidates, nms.max_hotspots)))
    return verified_hotspots(verifier, xyz, rgb, candidates, eyes, cfg, nms.max_hotspots)
