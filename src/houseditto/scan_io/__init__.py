"""Reading and writing scans a user brings: PLY (ascii, binary little- or big-endian), PCD (ascii,
binary, binary_compressed), NPZ (houseditto's own); metres. Suffixes are matched case-insensitively.

Every problem with a file raises :class:`~houseditto.errors.InputFileError` (one line: file and
problem). After parsing, values are validated: coordinates must fit float32; points with NaN or
infinite coordinates (organised RealSense/PCL clouds mark missing depth so) are dropped, counted in
``meta["dropped_nonfinite"]`` and logged as a warning on the ``houseditto`` logger; colours are
scaled by their declared type (uchar ÷ 255, ushort ÷ 65535, float as is and within [0, 1]) and
refused out of range; a cloud without colour gets grey. A PCD ``VIEWPOINT`` is recorded as
``meta["viewpoints"] = [[x, y, z]]`` in the output frame (with ``meta["viewpoint_is_default"]`` when
it is PCL's default ``0 0 0 1 0 0 0``, which a writer may have left without meaning it).

A real scan may come with y up (phones, many SLAM tools): ``up="y"`` rotates it into the z-up world
frame (x, y, z) ↦ (x, −z, y).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from houseditto.errors import InputFileError
from houseditto.io_utils import as_float32_array, atomic_write_bytes, checked_path, finite_points, read_file_bytes
from houseditto.scan_io._common import RawCloud, colour_to_unit
from houseditto.scan_io.axes import from_z_up, to_z_up
from houseditto.scan_io.pcd import read_pcd_raw
from houseditto.scan_io.ply import read_ply_raw
from houseditto.types import PointCloud, ScenePointCloud

__all__ = ["from_z_up", "load_levelled_scan", "load_scan", "read_cloud_file", "read_pcd", "read_ply", "to_z_up",
           "write_ply"]

CLOUD_SUFFIXES = (".ply", ".pcd", ".npz")


def _validated(raw: RawCloud, path) -> tuple[np.ndarray, np.ndarray | None, dict]:
    """(xyz (M, 3) float64 finite within float32, rgb (M, 3) float32 in [0, 1] or None, meta)."""
    keep = finite_points(raw.xyz, path)
    xyz = raw.xyz[keep]
    as_float32_array(xyz, path, "the coordinates")
    rgb = None if raw.colour is None else colour_to_unit(raw.colour[keep], raw.colour_types, path)
    meta = dict(raw.meta)
    dropped = int(len(keep) - keep.sum())
    if dropped:
        meta["dropped_nonfinite"] = dropped
    return xyz, rgb, meta


def read_ply(path: str | Path) -> tuple[np.ndarray, np.ndarray | None]:
    """(M, 3) float64 xyz and (M, 3) float32 rgb in [0, 1] (or None) of a PLY's vertex element, points
    with non-finite coordinates dropped."""
    path = checked_path(path)
    xyz, rgb, _ = _validated(read_ply_raw(read_file_bytes(path), path), path)
    return xyz, rgb


def read_pcd(path: str | Path) -> tuple[np.ndarray, np.ndarray | None]:
    """(M, 3) float64 xyz and (M, 3) float32 rgb in [0, 1] (or None) of a PCD, points with non-finite
    coordinates dropped."""
    path = checked_path(path)
    xyz, rgb, _ = _validated(read_pcd_raw(read_file_bytes(path), path), path)
    return xyz, rgb


def read_cloud_file(path: str | Path, up: str = "z") -> PointCloud:
    """A cloud from ``.ply``, ``.pcd`` or ``.npz`` (houseditto), z-up world frame, validated."""
    path = checked_path(path)
    if up not in ("z", "y"):
        raise ValueError(f"up must be 'z' or 'y', got {up!r}")
    suffix = path.suffix.lower()
    if suffix not in CLOUD_SUFFIXES:
        raise InputFileError(path, f"unsupported cloud format {path.suffix[:20]!r} (use .ply, .pcd or .npz)")
    if suffix == ".npz":
        c = PointCloud.load(path)
        return PointCloud(to_z_up(c.xyz, up), c.rgb, c.truth, c.meta)
    data = read_file_bytes(path)
    raw = read_ply_raw(data, path) if suffix == ".ply" else read_pcd_raw(data, path)
    xyz, rgb, meta = _validated(raw, path)
    rgb = np.full_like(xyz, 0.5, dtype=np.float32) if rgb is None else rgb
    meta = {"source": str(path), **meta}
    if raw.viewpoints is not None:
        meta["viewpoints"] = to_z_up(raw.viewpoints, up).tolist()
    return PointCloud(to_z_up(xyz, up), rgb, None, meta)


def write_ply(path: str | Path, xyz: np.ndarray, rgb: np.ndarray | None = None) -> None:
    """Binary little-endian PLY with float xyz and uchar rgb (atomic)."""
    xyz = np.asarray(xyz, dtype=np.float32)
    fields = [("x", "<f4"), ("y", "<f4"), ("z", "<f4")]
    if rgb is not None:
        fields += [("red", "u1"), ("green", "u1"), ("blue", "u1")]
    arr = np.zeros(len(xyz), dtype=np.dtype(fields))
    arr["x"], arr["y"], arr["z"] = xyz.T
    if rgb is not None:
        c = np.clip(np.round(np.asarray(rgb) * 255), 0, 255).astype(np.uint8)
        arr["red"], arr["green"], arr["blue"] = c.T
    props = "".join(f"property {'float' if t == '<f4' else 'uchar'} {n}\n" for n, t in fields)
    header = f"ply\nformat binary_little_endian 1.0\nelement vertex {len(xyz)}\n{props}end_header\n"
    atomic_write_bytes(path, header.encode("ascii") + arr.tobytes())


def load_scan(path: str | Path, up: str = "z") -> ScenePointCloud:
    """A scene cloud from ``.npz`` (houseditto), ``.ply`` or ``.pcd``, in the z-up world frame."""
    c = read_cloud_file(path, up)
    return ScenePointCloud(c.xyz, c.rgb, c.truth, c.meta)


def load_levelled_scan(path: str | Path, up: str = "z", cfg=None):
    """``(scan, frame)``: the scan of :func:`load_scan` with its units fixed and its floor levelled to
    z = 0 (:func:`houseditto.scan_io.frame.level_frame`), and that frame (to map results back)."""
    from houseditto.scan_io.frame import LevelConfig, level_frame

    c = read_cloud_file(path, up)
    frame = level_frame(c.xyz, up, cfg or LevelConfig())
    meta = dict(c.meta)
    if meta.get("viewpoints") is not None:
        meta["viewpoints"] = frame.to_world(np.asarray(meta["viewpoints"], np.float64)).tolist()
    return ScenePointCloud(frame.to_world(c.xyz), c.rgb, c.truth, meta), frame
