"""The geometric stage: fit the rigid motion of the moving part between the before and after clouds,
read its joint (screw axis), segment the whole part, and decide whether it replaces the network's.

Modules, in the order of the data: :mod:`.config` (every threshold, documented), :mod:`.evidence`
(change detection, the floor, connected pieces, how a motion explains each point),
:mod:`.visibility` (free space the cameras saw), :mod:`.sliding` (drawers and sliding panels),
:mod:`.segmentation` (the points to fit and the whole part), :mod:`.fit` (multi-start ICP),
:mod:`.acceptance` (the estimate: :func:`refine_with_geometry`, :func:`geometric_only`).
Metres, radians, world frame (z up).
"""

from houseditto.pipeline.geometric.acceptance import geometric_only, motion_of, refine_with_geometry
from houseditto.pipeline.geometric.config import GeometryConfig
from houseditto.pipeline.geometric.evidence import changed_points
from houseditto.pipeline.geometric.fit import FitMemo, acceptable, explained_fraction, fit_moving_part
from houseditto.pipeline.geometric.segmentation import fit_segmentation, part_segmentation
from houseditto.pipeline.geometric.sliding import footprint_masks, sliding_fit_extension, sliding_part_extension
from houseditto.pipeline.geometric.visibility import SeenSpace, seen_spaces

__all__ = [
    "FitMemo",
    "GeometryConfig",
    "SeenSpace",
    "acceptable",
    "changed_points",
    "explained_fraction",
    "fit_moving_part",
    "fit_segmentation",
    "footprint_masks",
    "geometric_only",
    "motion_of",
    "part_segmentation",
    "refine_with_geometry",
    "seen_spaces",
    "sliding_fit_extension",
    "sliding_part_extension",
]
