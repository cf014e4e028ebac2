"""Every file of the digital twin in one call: URDF (+ static mesh and collision) and PLY clouds.

Frames and units as in :mod:`houseditto.export.urdf` and :mod:`houseditto.export.clouds` (world frame,
z up, metres, radians).
"""

from __future__ import annotations

from pathlib import Path

from houseditto.export.collision import CollisionConfig


def write_twin(model, out_dir: str | Path, collision: CollisionConfig | None = None) -> dict[str, Path]:
    """Write ``scene.urdf``, ``static.obj``, ``static.ply``, ``segmented.ply`` and ``parts/*.ply`` for a
    :class:`~houseditto.pipeline.scene_model.SceneModel` into ``out_dir``; returns their paths
    (keys ``urdf``, ``static_mesh`` when the static scan is not empty, and those of
    :func:`~houseditto.export.clouds.write_cloud_files`)."""
    from houseditto.export.clouds import write_cloud_files
    from houseditto.export.urdf import write_scene_urdf

    out = Path(out_dir)
    paths = {"urdf": write_scene_urdf(model, out, collision)}
    if (out / "static.obj").exists() and len(model.static_xyz):
        paths["static_mesh"] = out / "static.obj"
    paths.update(write_cloud_files(model, out))
    return paths
