"""Scan smoothing: a rough scan's points projected onto their local planes before the networks see it.

The affordance map and the verifier learnt on exact renders, where a front is a plane and a gap
between two fronts is a clean step. Depth noise turns each face into a slab a few millimetres
thick: on the validation source at the noise study's ``depth-5mm`` sensor the fused scan's roughness
(:func:`~houseditto.geometry.roughness`) is ~9 mm and the system found 38% of the parts it finds
without noise. A scan rougher than ``min_roughness_m`` is therefore smoothed
(:func:`~houseditto.geometry.project_to_local_planes`): every point moves along its neighbourhood's
normal onto the plane of its ``neighbours`` nearest points, which averages the noise across the face
and leaves the surface where it is. Exact renders (roughness 0) are left as they are, so a
noiseless run is unchanged; a real scan (a phone's LiDAR, a depth camera) is smoothed like a
simulated noisy one. Only the scan is smoothed; the observations of each pull go to the
articulation stage as measured (its tolerances are set for noisy clouds).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, replace

from houseditto.sim.sensing import TRAINING_SCAN, ScanConfig
from houseditto.types import ScenePointCloud

log = logging.getLogger("houseditto")


@dataclass(frozen=True)
class SmoothConfig:
    """When and how a scan is smoothed (module docstring); metres."""

    enabled: bool = True
    """Smooth rough scans (off: every scan as measured)."""
    min_roughness_m: float = 0.001
    """A scan whose roughness exceeds this (m) is smoothed: exact renders give 0; the noise study's
    lightest depth noise (``depth-2mm``) gave ~3.6 mm on the validation source before its scans were
    fused nearest first, 1.6 mm since (scenes 01 and 09), which 2 mm took for exact: not smoothed,
    and the coverage phase stopped at the exact scans' score (``coverage.min_score_rough``), 71 of 94
    parts against 78 smoothed on the code before."""
    neighbours: int = 32
    """Points of each local plane: on the validation source at ``depth-5mm`` 32 take the scan's
    roughness from ~9 mm to ~1.6 mm (16: ~3 mm), at ~2 s per 150k points."""


def smooth_scan(scan: ScenePointCloud, cfg: SmoothConfig = SmoothConfig(),
                measure: ScanConfig = TRAINING_SCAN) -> ScenePointCloud:
    """``scan`` with its points projected onto their local planes when it is rougher than
    ``cfg.min_roughness_m`` (module docstring), else ``scan`` itself; the roughness is measured as the
    scan's close pass measures it (``measure``'s ``roughness_neighbours`` and ``roughness_samples``).
    The smoothed scan's ``meta["smoothed"]`` records the roughness before and after and the neighbours
    used."""
    from houseditto.geometry import project_to_local_planes, roughness

    if not cfg.enabled or len(scan) == 0:
        return scan
    before = roughness(scan.xyz, measure.roughness_neighbours, measure.roughness_samples)
    if before <= cfg.min_roughness_m:
        return scan
    xyz = project_to_local_planes(scan.xyz, cfg.neighbours).astype(scan.xyz.dtype)
    after = roughness(xyz, measure.roughness_neighbours, measure.roughness_samples)
    log.info("scan roughness %.4f m: smoothed over %d neighbours to %.4f m", before, cfg.neighbours, after)
    meta = {**scan.meta, "smoothed": {"roughness_before_m": before, "roughness_after_m": after,
                                      "neighbours": cfg.neighbours}}
    return replace(scan, xyz=xyz, meta=meta)
