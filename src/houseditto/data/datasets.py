"""Torch datasets over collected shards, with augmentations that respect physics.

Augmentations: a random rotation about the world z axis (gravity stays down; axes, pivots and contact
points rotate with the points), small Gaussian jitter of the coordinates (clipped), point dropout
(then resampling to the fixed count) and, for the hotspot networks, colour removal (a sample's colours
replaced by their brightness at a random gain: what is left is shading, i.e. geometry). Item ``i``
of epoch ``e`` is a deterministic function of
``(seed, e, i)``; call :meth:`set_epoch` to change epochs.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from houseditto.conventions import REVOLUTE
from houseditto.data.storage import dataset_seeds, load_shard


@dataclass(frozen=True)
class Augment:
    """``rotate_z``: uniform yaw in ±π; ``jitter_m``: σ of per-point noise (clipped at 3σ);
    ``dropout``: up to this fraction of points dropped before resampling."""

    rotate_z: bool = True
    """Rotate each sample by a uniform yaw in ±π about world z."""
    jitter_m: float = 0.003
    """σ of the per-point position noise (m, clipped at 3σ)."""
    dropout: float = 0.2
    """Up to this fraction of points is dropped before resampling."""
    colour_free_p: float = 0.0
    """Probability that a sample's colours are removed (:func:`colour_free`)."""


NO_AUGMENT = Augment(rotate_z=False, jitter_m=0.0, dropout=0.0)

GREY_GAIN = (0.6, 1.4)
"""Range of the random gain :func:`colour_free` applies to the brightness."""


def colour_free(rgb: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """``rgb`` (n, 3) in [0, 1] → its brightness (Rec. 601 luma) × a random gain, repeated in all three
    channels: the look of an untextured grey scene with the same shading."""
    luma = rgb @ np.array([0.299, 0.587, 0.114], dtype=rgb.dtype)
    grey = np.clip(luma * rng.uniform(*GREY_GAIN), 0.0, 1.0)
    return np.repeat(grey[:, None], 3, axis=1).astype(rgb.dtype)


def _rot_z(yaw: float) -> np.ndarray:
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]], dtype=np.float32)


def _resample(n_have: int, n_want: int, rng, dropout: float, must=None) -> np.ndarray:
    """Indices of ``n_want`` points out of ``n_have`` after dropout; ``must`` indices are kept first."""
    keep = np.arange(n_have)
    if dropout > 0 and n_have > 1:
        keep = keep[rng.random(n_have) >= rng.uniform(0, dropout)]
    if must is not None and len(must):
        must = np.asarray(must)[: n_want]
        rest = np.setdiff1d(keep, must, assume_unique=False)
        fill = rng.choice(rest, min(len(rest), n_want - len(must)), replace=False) if len(rest) else rest
        out = np.concatenate([must, fill])
    else:
        out = rng.choice(keep, min(len(keep), n_want), replace=False)
    if len(out) < n_want:  # pad by repeating points
        out = np.concatenate([out, rng.choice(out, n_want - len(out), replace=True)])
    return out


AFFORDANCE_LABELS = ("tried", "tried-static", "annotation")


class AffordanceBlocks:
    """Blocks of a scene scan around tried points, for point-wise affordance training.

    A block is the ``block_m`` × ``block_m`` square column (full height) centred on a tried point.
    Item: ``points`` (n, 6) float32 — xyz relative to the block centre in x, y (z kept: height above
    the floor) and rgb in [0, 1]; ``labels`` (n,) int64 — 1 moved, 0 did not, −1 never tried (ignored
    by the loss), 2 never tried but known not to move (label ``tried-static``). All points the robot
    tried in the block are kept. ``mined``: folders of hard examples (:mod:`houseditto.data.mining`)
    whose pull outcomes join a scene's tried points (a point tried both ways keeps the mined outcome);
    blocks stay centred on the random tries, so that walls and floors keep their share of blocks
    (centred on the hotspots too, the blocks crowd onto furniture and the walls' negatives fade).
    """

    def __init__(self, roots, n_points: int = 4096, block_m: float = 1.5, blocks_per_scene: int = 16,
                 augment: Augment = Augment(), seed: int = 0, label: str = "tried", mined=()):
        from houseditto.data.mining import load_mined

        self.roots = [Path(r) for r in ([roots] if isinstance(roots, str | Path) else roots)]
        self.n_points, self.block_m, self.per_scene = n_points, block_m, blocks_per_scene
        self.augment, self.seed, self.epoch = augment, seed, 0
        if label not in AFFORDANCE_LABELS:
            raise ValueError(f"label must be one of {AFFORDANCE_LABELS}, got {label!r}")
        self.label = label
        self.scenes = []
        for root in self.roots:
            for s in dataset_seeds(root):
                z = load_shard(root, s)
                labels = np.full(len(z["aff_xyz"]), -1, np.int8)
                labels[z["aff_try_index"]] = z["aff_try_label"]
                mined_index, mined_label = load_mined(mined, s)
                labels[mined_index] = mined_label
                self.scenes.append({"xyz": z["aff_xyz"], "rgb": z["aff_rgb"], "labels": labels,
                                    "centres": z["aff_try_index"], "part": z["aff_part_index"]})

    def set_epoch(self, epoch: int) -> None:
        self.epoch = epoch

    def __len__(self) -> int:
        return len(self.scenes) * self.per_scene

    def __getitem__(self, i: int) -> dict:
        import torch

        rng = np.random.default_rng([self.seed, self.epoch, i])
        sc = self.scenes[i // self.per_scene]
        centre = sc["xyz"][sc["centres"][rng.integers(len(sc["centres"]))]]
        inside = np.flatnonzero(np.all(np.abs(sc["xyz"][:, :2] - centre[:2]) <= self.block_m / 2, axis=1))
        labels_all = self._labels(sc)
        tried_inside = inside[sc["labels"][inside] >= 0]  # the robot's own tries are always kept
        pick = inside[_resample(len(inside), self.n_points, rng, self.augment.dropout,
                                must=np.searchsorted(inside, tried_inside))]
        xyz = sc["xyz"][pick] - np.array([centre[0], centre[1], 0.0], np.float32)
        xyz = self._augment_xyz(xyz, rng)
        rgb = sc["rgb"][pick].astype(np.float32)
        if self.augment.colour_free_p > 0 and rng.random() < self.augment.colour_free_p:
            rgb = colour_free(rgb, rng)
        points = np.concatenate([xyz, rgb], axis=1).astype(np.float32)
        return {"points": torch.from_numpy(points), "labels": torch.from_numpy(labels_all[pick].astype(np.int64))}

    def _labels(self, sc) -> np.ndarray:
        if self.label == "tried":
            return sc["labels"]
        if self.label == "tried-static":
            return sc.setdefault("tried-static", tried_static_labels(sc["labels"], sc["part"]))
        return sc.setdefault("annotation", annotation_labels(sc["xyz"], sc["part"]))

    def _augment_xyz(self, xyz, rng) -> np.ndarray:
        a = self.augment
        if a.rotate_z:
            xyz = xyz @ _rot_z(rng.uniform(-np.pi, np.pi)).T
        if a.jitter_m > 0:
            xyz = xyz + np.clip(rng.normal(0, a.jitter_m, xyz.shape), -3 * a.jitter_m, 3 * a.jitter_m)
        return xyz.astype(np.float32)


def tried_static_labels(tried: np.ndarray, part_index: np.ndarray) -> np.ndarray:
    """The pull outcomes, plus every untried point of a static body as a known negative
    (:data:`~houseditto.models.affordance.INFERRED_NEGATIVE`, weighted apart by the loss).

    The gripper links to the body it touches, so a pull on static geometry (walls, carcasses, counters)
    never moves a part: its outcome is known without simulating it. Points on movable parts keep
    only their tried outcomes — whether a pull there opens the part (handle side or hinge side) is
    what the robot learns by trying.
    """
    from houseditto.models.affordance import INFERRED_NEGATIVE

    out = tried.copy()
    out[(out < 0) & (part_index < 0)] = INFERRED_NEGATIVE
    return out


def annotation_labels(xyz: np.ndarray, part_index: np.ndarray) -> np.ndarray:
    """Annotation-style labels (the 3D AffordanceNet stand-in): every point of every openable part is
    positive, everything else negative — regardless of whether pulling there works."""
    return (part_index >= 0).astype(np.int8)


class ArticulationSamples:
    """Before/after object clouds with contacts and the joint, for the articulation network.

    Item (all float32 unless said): ``before`` / ``after`` (n, 6) xyz (relative to the hotspot,
    metres) + rgb; ``before_mobile`` / ``after_mobile`` (n,) float 0/1; ``contact_before`` /
    ``contact_after`` (3,); ``joint_type`` int64 (1 revolute, 0 prismatic); ``axis`` (3,) unit;
    ``pivot`` (3,) (relative to the hotspot); ``state`` () rad or m; ``category`` str.
    """

    def __init__(self, roots, n_points: int = 2048, augment: Augment = Augment(), seed: int = 0):
        self.roots = [Path(r) for r in ([roots] if isinstance(roots, str | Path) else roots)]
        self.n_points, self.augment, self.seed, self.epoch = n_points, augment, seed, 0
        self.items = []
        for root in self.roots:
            for s in dataset_seeds(root):
                z = load_shard(root, s)
                for k in range(len(z["art_state"])):
                    item = {key: z[f"art_{key}"][k] for key in ("axis", "pivot", "centre", "contact_before",
                                                                "contact_after", "state", "joint_type",
                                                                "category", "kind")}
                    for side in ("before", "after"):
                        a, b = z[f"art_{side}_offsets"][k], z[f"art_{side}_offsets"][k + 1]
                        item[f"{side}_xyz"] = z[f"art_{side}_xyz"][a:b]
                        item[f"{side}_rgb"] = z[f"art_{side}_rgb"][a:b]
                        item[f"{side}_mobile"] = z[f"art_{side}_mobile"][a:b]
                    self.items.append(item)

    def set_epoch(self, epoch: int) -> None:
        self.epoch = epoch

    def __len__(self) -> int:
        return len(self.items)

    def __getitem__(self, i: int) -> dict:
        import torch

        rng = np.random.default_rng([self.seed, self.epoch, i])
        it = self.items[i]
        centre = it["centre"].astype(np.float32)
        rot = _rot_z(rng.uniform(-np.pi, np.pi)) if self.augment.rotate_z else np.eye(3, dtype=np.float32)
        out = {}
        for side in ("before", "after"):
            pick = _resample(len(it[f"{side}_xyz"]), self.n_points, rng, self.augment.dropout)
            xyz = (it[f"{side}_xyz"][pick] - centre) @ rot.T
            if self.augment.jitter_m > 0:
                j = self.augment.jitter_m
                xyz = xyz + np.clip(rng.normal(0, j, xyz.shape), -3 * j, 3 * j)
            out[side] = torch.from_numpy(np.concatenate([xyz, it[f"{side}_rgb"][pick]], 1).astype(np.float32))
            out[f"{side}_mobile"] = torch.from_numpy(it[f"{side}_mobile"][pick].astype(np.float32))
        for key in ("contact_before", "contact_after", "pivot"):
            out[key] = torch.from_numpy(((it[key] - centre) @ rot.T).astype(np.float32))
        out["axis"] = torch.from_numpy((it["axis"] @ rot.T).astype(np.float32))
        out["state"] = torch.tensor(float(it["state"]), dtype=torch.float32)
        out["joint_type"] = torch.tensor(int(str(it["joint_type"]) == REVOLUTE))
        out["category"] = str(it["category"])
        return out
