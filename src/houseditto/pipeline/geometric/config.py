"""Every threshold of the geometric stage, in one frozen dataclass with a docstring per field.

Units: metres, radians inside the code; fields named ``*_deg`` hold degrees. Frames: world, z up.
The defaults are the values the stage was tuned with on val interactions (the benchmark numbers
depend on them). Distances are set against the object observation's clouds: 1 cm voxels
(``ObserveConfig.voxel_m``), cameras 0.75 m from the hotspot with a 75° vertical field of view.
"""

from __future__ import annotations

from dataclasses import dataclass

SPACE_DIM = 3
"""Dimension of the space the points live in: clouds are (N, SPACE_DIM), rotations SPACE_DIM × SPACE_DIM."""


@dataclass(frozen=True)
class GeometryConfig:
    """Thresholds of change detection, the multi-start fit, segmentation and acceptance."""

    # --- acceptance --------------------------------------------------------------------------
    min_inliers: float = 0.7
    """Acceptance: least fraction of the fitted mobile points the final ICP pairs within its
    inlier distance. Below this the fit explains too little of what it claims moved."""
    max_rmse_m: float = 0.008
    """Acceptance: largest ICP residual (m) of the fitted pairs: under one 1 cm voxel, the residual
    of a rigid motion of the right points; a wrong segmentation or motion leaves more."""
    fallback_inlier_fraction: float = 0.5
    """An unaccepted fit may still replace the network's joint (as ``JointSource.UNACCEPTED_FIT``)
    only when its inlier ratio is at least this fraction of ``min_inliers``: failing by a little,
    not by far."""
    contact_min_chord_m: float = 0.03
    """The gripper contact's displacement (the chord) constrains the fitted joint
    (:mod:`~houseditto.pipeline.geometric.contact`) when at least this long (m) ..."""
    contact_tolerance_m: float | None = 0.005
    """... and a fitted joint is moved onto that constraint when the chord breaks it by more than this
    (m: a hinge's contact moving along its axis, a slide's moving across it; a real arm knows where its
    hand is to a few mm). None: the contact is not used after the fit."""
    contact_min_bow_m: float | None = 0.02
    """A hinge is held to the contact's path (the hand's trajectory, when recorded) when the path bows
    at least this far (m) from its chord: a turn of ~40° at 0.4 m from the hinge, where the arc's
    plane is pinned by a few mm of hand error to a few degrees. None: the path is not used."""
    contact_arc_floor_m: float = 0.001
    """A hinge fit stands against the path's arc when the path's points spread along its axis by at
    most the larger of this (m: an arm's encoders place the hand to ~1 mm; the simulator's, exactly)
    ..."""
    contact_arc_scatter: float = 3.0
    """... and this many times the path's RMS scatter about its own arc (the hand's noise, as the path
    shows it: a noisy hand's arc is trusted less); that noise over the arc's bow is how far the arc's
    axis may tilt (:meth:`~houseditto.pipeline.geometric.contact.Arc.tilt_rad`)."""
    contact_arc_max_tilt_deg: float = 2.0
    """An arc that may tilt more than this (deg) bows too little to hold a hinge fit's axis (it still
    makes the part a hinge): validation source scene_01's fridge doors swept arcs of 2.6° and 2.7°
    (bows of 2 cm), and the one held to it came out 2.7° off where its fit was 0.5° off; the arcs of
    pulls of 40–90° at 0.3–0.6 m tilt 1.3–2.0°."""
    contact_refit_deg: float | None = 5.0
    """A hinge the contact turned by more than this (deg) was fitted wrong, and its line with it: the
    motion is refit from the held joint (and held again) when that refit is acceptable (a wardrobe
    door fitted 45° off, held to 1.0° with its line 9.6 cm off: refit 2.7 cm). None: the held joint
    stands."""
    revolute_min_deg: float = 2.0
    """Rotation (deg) below which a fitted motion is a translation (prismatic) and is refined as one:
    GEOMETRY_NOTES measured this threshold typing 25 of 25 joints."""
    min_points: int = 30
    """Fewest mobile points, per cloud, a candidate or a segmentation needs to be fitted or grown:
    fewer cannot pin down six degrees of freedom through noise."""

    # --- change detection and reach ----------------------------------------------------------
    change_m: float = 0.02
    """A point has *changed* when the other cloud has no point within this (m): two 1 cm voxels, so
    resampling alone does not count; also the least translation that counts as moving (a motion that
    turns less than ``revolute_min_deg`` and moves less is no translation)."""
    reach_m: float = 0.8
    """Change detection, the fit's segmentation and its score look only this far (m) from the contact:
    the part the gripper held, not what moved elsewhere in the views."""
    segment_reach_m: float = 1.5
    """The reported (whole-part) segmentation reaches this far (m) from the contact: a room door is
    taller than the neighbourhood worth fitting."""
    floor_m: float = 0.015
    """Height (m) of the floor band above the cloud's ``floor_quantile`` height, left out of change
    detection, scoring and segmentation (1.5 voxels): floor points moved along the floor land on
    floor again."""
    floor_quantile: float = 0.01
    """Quantile of the points' heights taken as the floor level: the lowest 1%, robust to a few
    stray points below the floor."""
    floor_min_fraction: float = 0.05
    """The band is the floor only when it holds at least this fraction of the points; otherwise the
    views saw no floor and nothing is dropped."""

    # --- point-to-point evidence -------------------------------------------------------------
    inlier_m: float = 0.015
    """A moved point is explained by the motion when it lands within this (m) of the other cloud
    (1.5 voxels: a voxel's resampling jitter plus noise); also the ICP inlier distance, the widening of
    a sliding part's extent and the thickness of a sliding plane."""
    margin_m: float = 0.005
    """The motion must explain a point better than staying put by this (m) for the point to count
    as mobile: half a voxel, so a point both explanations fit alike is not taken for moved."""
    clip_factor: float = 4.0
    """Distances to the other cloud are clipped at ``clip_factor * inlier_m`` (:attr:`clip_m`): farther,
    neither explanation fits. A rotation's points count as carried within this bound (its fit error
    grows with the distance from the hinge)."""
    link_m: float = 0.025
    """Mobile points closer than this (m) are one connected piece (components through the contact):
    2.5 voxels, bridging a missing voxel on a surface but not the gap to an unrelated one."""
    facing_deg: float = 30.0
    """In the reported segmentation a rotation's loose matches (carried farther than ``inlier_m``) count
    only where the two surfaces' normals are within this angle (deg): a shelf revealed behind a door,
    turned back, lands near the closed door but crosswise."""

    # --- sliding parts (drawers, sliding panels) ---------------------------------------------
    thin_front_m: float = 0.2
    """A translating part whose explained span along the motion is shorter than this (m) is a front:
    its extent is opened towards the undecided points (a drawer's tray lies behind its front)."""
    footprint_m: float = 0.01
    """Cell size (m) of the footprint raster across the motion: a translation leaves cross
    coordinates unchanged, so the part's points all fall on its explained points' footprint."""
    footprint_close_cells: int = 2
    """Holes in the footprint raster of up to this many cells are closed (binary closing iterations):
    the sampling gaps of a 1 cm voxel cloud projected onto 1 cm cells."""
    inset_m: float = 0.01
    """Points neither explanation fits (and, in the reported segmentation, points both fit) must lie
    this far (m) inside the footprint: the carcass walls a drawer slides between lie at its front's edge."""
    extent_quantile: float = 0.01
    """The part's extent along the motion is the (q, 1 - q) quantile span of its explained points
    (widened by ``inlier_m``): 1% trimmed each side, robust to a few stray matches."""
    attach_fit_links: float = 4.0
    """Grown pieces of the points to fit join when within ``attach_fit_links * link_m`` of the part
    found so far: close, since a wrong piece would bias the fit."""
    attach_part_links: float = 8.0
    """Grown pieces of the reported part join when within ``attach_part_links * link_m``: the front,
    or the carcass rail above it, hides the tray just behind it."""
    plane_samples: int = 2000
    """Most explained points (evenly spaced) the sliding-plane test fits a plane to: plenty for a
    plane, and it bounds the SVD's cost."""
    plane_tol_deg: float = 10.0
    """A sliding panel's plane contains the motion direction within this angle (deg): the panel
    slides in its own plane, a drawer's front is across its motion."""
    basis_swap_cos: float = 0.9
    """Building a basis across a direction ``u``: the reference axis is swapped for another when
    ``|u · ref|`` reaches this cosine (nearly parallel, the cross product is ill-conditioned). It picks
    the footprint raster's orientation across the motion (and the z-buffers' image axes)."""

    # --- multi-start fit ---------------------------------------------------------------------
    start_samples: int = 300
    """Most candidate points (evenly spaced) the coarse starts are fitted on: cheap, and enough to
    rank the starts."""
    start_angles_deg: tuple[float, ...] = (0.0, 30.0, 60.0, 95.0)
    """Start rotations (deg) about each principal axis of the candidate points, both signs (the first,
    0, is the identity): GEOMETRY_NOTES found 60° openings need a start near them; 95° covers a
    door opened past square."""
    start_iterations: int = 20
    """ICP iterations of each coarse start (translation-only and anchored starts)."""
    start_tie: float = 0.005
    """Starts whose score (:func:`explained_fraction`) is within this of the best are a near-tie, won
    by the smaller rotation: a flat panel fits as well turned as slid, and sliding is the simpler story."""
    refine_samples: int = 2500
    """Most segmented mobile before points (evenly spaced) the refining ICP fits: it bounds the cost
    (GEOMETRY_NOTES: ~0.06 s per estimate at 3-7k points, sub-degree axes)."""
    refine_iterations: tuple[int, ...] = (40, 20)
    """ICP iterations of each refining pass; the clouds are re-segmented before each pass with the
    previous pass's motion."""
    anchor_weight: float = 0.1
    """Weight (fraction of the total) of the contact correspondence (gripper contact before → after) in
    every ICP: it pins the in-plane slip flat fronts otherwise allow, without overruling the surfaces."""
    score_samples: int = 1500
    """Most before points (evenly spaced, within ``reach_m``) on which a motion's explained fraction is
    scored."""
    score_tie: float = 0.01
    """Candidates whose refined motion explains within this of the most are tied, won by the lowest
    residual; also the margin by which an unaccepted fit must explain more than the network's motion."""
    max_rotation_deg: float = 150.0
    """Largest rotation (deg) one pull can cause: a flat symmetric panel fits as well flipped by 180°."""

    # --- flat parts --------------------------------------------------------------------------
    flat_ratio: float = 0.05
    """A part is flat (a door, lid or flap front) when its before segment's smallest principal spread
    (singular value) is under this fraction of its largest."""
    hinge_off_plane_deg: float = 15.0
    """A flat part hinges about an axis in its own plane; a rotation fitted to one whose axis leaves
    the plane by more than this (deg) is a spin in the plane that a featureless front does not pin
    down, and the fit is redone from the swing that turns the part's plane as fitted about an axis in
    it. Correct fits on val and validation-source interactions leave it by at most 4.5°."""
    hinge_reach_m: float | None = 0.05
    """A hinge is fixed to its part's edge. A rotation fitted with its axis line farther than this (m)
    from every point of the part is redone flipped — the same swing preceded by a half turn of the
    part about the contact — which a part grasped at its middle fits about as well (a microwave
    door's 100° swing read as 80° about a line 20 cm from the door); the flipped fit wins when its
    line passes within this of the part and it explains at least ``hinge_flip_score_ratio`` as much.
    None: not used (the classical baseline, :func:`~.acceptance.geometric_only`)."""
    hinge_flip_score_ratio: float = 0.8
    """A flipped fit whose hinge lies at the part wins over one whose hinge cannot (``hinge_reach_m``)
    when it explains at least this fraction of what that one explains: the three misread swings
    traced (validation-source doors) explained 1.0–1.2 times what their true motion did; on 49 demo
    interactions the four fits it was tried on had flips explaining 0.42–0.66 times as much, their
    lines 8–29 cm from their parts."""

    # --- free space (known cameras) ----------------------------------------------------------
    seen_bin_rad: float = 0.012
    """Direction bin (rad) of the z-buffers (:class:`~.visibility.SeenSpace`): 9 mm at the observation's 0.75 m,
    about a 1 cm voxel, so a voxel cloud fills nearly every bin (``seen_fill_bins`` fills the rest)."""
    seen_tol_m: float = 0.03
    """A place was seen empty when a z-buffer holds a surface farther than it by more than this (m):
    three voxels, so a point on (or just in front of) the surface seen is not."""
    seen_cone_cos: float = 0.5
    """The z-buffers cover directions within arccos of this of their look direction (0.5: 60°),
    wider than the observation cameras' field of view (37.5° half-angle vertically)."""
    seen_fill_bins: int = 1
    """Holes in a z-buffer of this many bins are filled from their neighbours' nearest depth (a
    ``2 k + 1`` minimum filter): gaps of a voxel-downsampled cloud, not real openings."""

    @property
    def clip_m(self) -> float:
        """Distance clip (m): ``clip_factor * inlier_m``."""
        return self.clip_factor * self.inlier_m
