"""The twin's point clouds as PLY files that MeshLab, CloudCompare, Open3D and trimesh open.

Format: binary little-endian PLY, one ``vertex`` element with ``float x, y, z`` (metres, world
frame, z up) and ``uchar red, green, blue`` (:func:`houseditto.scan_io.write_ply`).

Files written by :func:`write_cloud_files` into the output folder:

- ``static.ply``: the scan without the parts, in its scanned colours;
- ``parts/part_XX_<label>.ply``: each part's segment in the scanned state (joint state 0), in the
  part's colour (:func:`part_colour`); ``parts/part_XX_<label>_opened.ply``: its points as last
  observed, at the state ``opened_state``;
- ``segmented.ply``: the static scan plus every part segment in its colour, one file to look at.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from houseditto.export.labels import part_label, part_name

# distinct, saturated colours (rgb in [0, 1]) for parts; the static scan keeps its own colours
PALETTE = np.array([[0.90, 0.10, 0.10], [0.10, 0.45, 0.90], [0.10, 0.70, 0.20], [0.95, 0.55, 0.05],
                    [0.60, 0.20, 0.80], [0.05, 0.75, 0.75], [0.90, 0.20, 0.60], [0.55, 0.35, 0.10],
                    [0.95, 0.85, 0.10], [0.30, 0.30, 0.30]])


def part_colour(index: int) -> np.ndarray:
    """(3,) rgb in [0, 1] of the ``index``-th part (cycles through :data:`PALETTE`)."""
    return PALETTE[int(index) % len(PALETTE)]


def write_cloud_files(model, out_dir: str | Path) -> dict[str, Path]:
    """Write the PLY files above for a :class:`~houseditto.pipeline.scene_model.SceneModel`;
    returns ``{"static": path, "segmented": path, "part_<id>": path, "opened_<id>": path, ...}``."""
    from houseditto.scan_io import write_ply

    out = Path(out_dir)
    (out / "parts").mkdir(parents=True, exist_ok=True)
    for old in (out / "parts").glob("part_*.ply"):  # an earlier run's parts, maybe labelled otherwise
        old.unlink()
    paths: dict[str, Path] = {}
    static_xyz = np.asarray(model.static_xyz, dtype=np.float32).reshape(-1, 3)
    static_rgb = np.asarray(model.static_rgb, dtype=np.float32).reshape(-1, 3)
    if len(static_rgb) != len(static_xyz):
        static_rgb = np.full_like(static_xyz, 0.5)
    paths["static"] = out / "static.ply"
    write_ply(paths["static"], static_xyz, static_rgb)
    all_xyz, all_rgb = [static_xyz], [static_rgb]
    for i, p in enumerate(model.parts):
        name = part_name(p, part_label(p))
        colour = part_colour(i)
        for key, xyz, suffix in (("part", p.segment_xyz, ""), ("opened", p.opened_xyz, "_opened")):
            xyz = np.asarray(xyz, dtype=np.float32).reshape(-1, 3)
            rgb = np.repeat(colour[None].astype(np.float32), len(xyz), axis=0)
            paths[f"{key}_{p.id}"] = out / "parts" / f"{name}{suffix}.ply"
            write_ply(paths[f"{key}_{p.id}"], xyz, rgb)
            if key == "part":
                all_xyz.append(xyz)
                all_rgb.append(rgb)
    paths["segmented"] = out / "segmented.ply"
    write_ply(paths["segmented"], np.concatenate(all_xyz), np.concatenate(all_rgb))
    return paths
