"""A still picture of a discovered scene (PNG): what ``viewer.html`` shows, for a README or a paper.

Two views side by side — from above and from the front-left, 30° up — of the static scan in grey and
each part in its own colour, opened to the end of its observed range, with its joint axis drawn as an
arrow (revolute through its pivot, prismatic from the part's centre) and its label (door 3, drawer 5,
…). Needs matplotlib (the ``bench`` or ``dev`` extra).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from houseditto.errors import HousedittoError
from houseditto.viz.scene_views import STATIC_GREY, part_colours

MAX_STATIC_POINTS = 40_000
"""At most this many static points are drawn (evenly spaced): the picture, not the data."""
ARROW_M = {"revolute": 0.6, "prismatic": 0.4}
"""Drawn length of a joint axis arrow (m)."""


def _opened(part) -> np.ndarray:
    """The part's points moved to the end of its observed range (the state farthest from closed)."""
    from houseditto.export.boxes import joint_motion

    state = part.range[1] if abs(part.range[1]) >= abs(part.range[0]) else part.range[0]
    rot, shift = joint_motion(part.joint_type, part.axis, part.pivot, state)
    return part.segment_xyz @ rot.T + shift


def write_snapshot(model, path: str | Path, title: str) -> Path:
    """Write the picture of ``model`` (a :class:`~houseditto.pipeline.scene_model.SceneModel`) to ``path``."""
    try:
        import matplotlib
    except ImportError:
        raise HousedittoError("a PNG needs matplotlib: pip install 'houseditto[bench]'") from None
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from houseditto.export.labels import label_text, part_labels

    static = model.static_xyz[np.linspace(0, len(model.static_xyz) - 1, min(len(model.static_xyz),
                                                                          MAX_STATIC_POINTS)).astype(int)]
    labels, colours = part_labels(model.parts), part_colours(max(len(model.parts), 1))
    fig = plt.figure(figsize=(12, 5.5))
    for k, (elev, azim) in enumerate(((90, -90), (30, -60))):
        ax = fig.add_subplot(1, 2, k + 1, projection="3d")
        ax.scatter(*static.T, s=0.3, c=[STATIC_GREY], alpha=0.35, depthshade=False)
        for p, colour in zip(model.parts, colours):
            pts = _opened(p)
            ax.scatter(*pts.T, s=1.0, c=[colour], depthshade=False)
            start = p.pivot if p.joint_type == "revolute" else pts.mean(axis=0)
            ax.quiver(*start, *(ARROW_M[p.joint_type] * np.asarray(p.axis)), color=colour, linewidth=2)
            if k == 1:
                ax.text(*pts.mean(axis=0), f"{label_text(labels[p.id])} {p.id}", fontsize=7)
        lo, hi = static.min(axis=0), static.max(axis=0)
        ax.set_box_aspect(np.maximum(hi - lo, 1e-3))
        ax.view_init(elev=elev, azim=azim)
        ax.set_axis_off()
    fig.suptitle(title, fontsize=11)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)
