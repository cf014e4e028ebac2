"""Viewer pages for houseditto values: a scan with its ground-truth parts and joint axes."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from houseditto.types import PointCloud
from houseditto.viz.html_viewer import Arrow, CloudLayer, write_viewer_html

STATIC_GREY = (0.6, 0.6, 0.6)


def part_colours(n: int) -> np.ndarray:
    """(n, 3) distinct, saturated rgb colours (golden-ratio hues), deterministic."""
    import colorsys

    return np.array([colorsys.hsv_to_rgb((0.61803398875 * i) % 1.0, 0.85, 0.95) for i in range(n)])


def truth_layer(cloud: PointCloud) -> CloudLayer:
    """Static points grey, each movable part in its own colour."""
    part = cloud.truth.part_index
    colours = np.tile(np.asarray(STATIC_GREY, dtype=np.float64), (len(cloud), 1))
    pal = part_colours(max(len(cloud.truth.joints), 1))
    colours[part >= 0] = pal[part[part >= 0]]
    return CloudLayer("ground-truth parts", cloud.xyz, colours, visible=False)


def joint_arrows(cloud: PointCloud) -> list[Arrow]:
    pal = part_colours(max(len(cloud.truth.joints), 1))
    return [Arrow(j.pivot, j.axis, 0.4 if j.is_prismatic else 0.6, tuple(pal[i]), f"{j.name} ({j.joint_type})")
            for i, j in enumerate(cloud.truth.joints)]


def write_cloud_viewer(cloud: PointCloud, path: str | Path, title: str) -> Path:
    """A page with the cloud in colour and, when it has truth, its parts and joint axes."""
    layers = [CloudLayer("rgb", cloud.xyz, cloud.rgb)]
    arrows: list[Arrow] = []
    info = {"points": f"{len(cloud):,}"}
    if cloud.meta.get("renders"):
        info["renders"] = str(cloud.meta["renders"])
    if cloud.truth is not None:
        layers.append(truth_layer(cloud))
        arrows = joint_arrows(cloud)
        info["movable parts (truth)"] = str(len(cloud.truth.joints))
    write_viewer_html(path, layers, title, arrows, info)
    return Path(path)


def heat_colours(scores: np.ndarray) -> np.ndarray:
    """(N, 3) blue (0) → red (1) colour ramp."""
    s = np.clip(np.asarray(scores, dtype=np.float64), 0.0, 1.0)[:, None]
    return np.concatenate([s, 0.25 * (1 - np.abs(2 * s - 1)), 1.0 - s], axis=1)


def write_affordance_viewer(cloud: PointCloud, scores: np.ndarray, hotspots, path: str | Path, title: str) -> Path:
    """The scan in colour, its affordance map, and the hotspots as normal arrows."""
    layers = [CloudLayer("rgb", cloud.xyz, cloud.rgb, visible=False),
              CloudLayer("affordance", cloud.xyz, heat_colours(scores))]
    arrows = [Arrow(h.point, h.normal, 0.2, (1.0, 1.0, 0.2), f"hotspot {i}: score {h.score:.2f}")
              for i, h in enumerate(hotspots)]
    info = {"points": f"{len(cloud):,}", "hotspots": str(len(hotspots)),
            "mean affordance": f"{float(np.mean(scores)):.3f}"}
    write_viewer_html(path, layers, title, arrows, info)
    return Path(path)


def write_twin_viewer(model, path: str | Path, title: str, info: dict[str, str] | None = None) -> Path:
    """The discovered scene: static points grey (or in scan colours), each part in its own colour on
    a slider that moves it through its observed range, joint axes as arrows."""
    from houseditto.export.labels import label_text, part_labels
    from houseditto.viz.html_viewer import LayerJoint

    pal = part_colours(max(len(model.parts), 1))
    layers = [CloudLayer("static (grey)", model.static_xyz, np.tile(STATIC_GREY, (len(model.static_xyz), 1))),
              CloudLayer("static (scan colours)", model.static_xyz, model.static_rgb, visible=False)]
    arrows = []
    labels = part_labels(model.parts)
    for p, colour in zip(model.parts, pal):
        word = label_text(labels[p.id])
        name = f"{word} {p.id} ({p.joint_type})"
        joint = LayerJoint(f"{word} {p.id}", p.joint_type, tuple(p.axis), tuple(p.pivot), p.range[0],
                           p.range[1])
        layers.append(CloudLayer(name, p.segment_xyz, np.tile(colour, (len(p.segment_xyz), 1)), joint=joint))
        arrows.append(Arrow(p.pivot, p.axis, 0.6 if p.joint_type == "revolute" else 0.4, tuple(colour),
                            f"{name}: axis {np.round(p.axis, 2).tolist()}"))
    rows = {"parts": str(len(model.parts)), **(info or {})}
    write_viewer_html(path, layers, title, arrows, rows)
    return Path(path)
