"""Reading and writing scans a user brings: PLY (ascii / binary little-endian), PCD (ascii / binary),
NPZ; metres.

A real scan may come with y up (phones, many SLAM tools): ``up="y"`` rotates it into the z-up world
frame (x, y, z) ↦ (x, −z, y). Colours are returned in [0, 1]; a scan without colour gets grey.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from houseditto.errors import InputFileError
from houseditto.io_utils import atomic_write_bytes
from houseditto.types import PointCloud, ScenePointCloud

_PLY_TYPES = {"char": "i1", "uchar": "u1", "int8": "i1", "uint8": "u1", "short": "i2", "ushort": "u2",
              "int16": "i2", "uint16": "u2", "int": "i4", "uint": "u4", "int32": "i4", "uint32": "u4",
              "float": "f4", "float32": "f4", "double": "f8", "float64": "f8"}


def read_ply(path: str | Path) -> tuple[np.ndarray, np.ndarray | None]:
    """(N, 3) float64 xyz and (N, 3) float32 rgb in [0, 1] (or None) of a PLY's vertex element."""
    path = Path(path)
    data = path.read_bytes()
    end = data.find(b"end_header")
    if not data.startswith(b"ply") or end < 0:
        raise InputFileError(path, "not a PLY file (no 'ply' magic or 'end_header')")
    header = data[:end].decode("ascii", "replace").splitlines()
    body = data[data.index(b"\n", end) + 1:]
    fmt, n, props, in_vertex = None, 0, [], False
    for line in header:
        parts = line.split()
        if not parts:
            continue
        if parts[0] == "format":
            fmt = parts[1]
        elif parts[0] == "element":
            in_vertex = parts[1] == "vertex"
            if in_vertex:
                n = int(parts[2])
            elif not props and n == 0:
                raise InputFileError(path, "the vertex element must come first")
        elif parts[0] == "property" and in_vertex:
            if parts[1] == "list":
                raise InputFileError(path, "list properties in the vertex element are not supported")
            if parts[1] not in _PLY_TYPES:
                raise InputFileError(path, f"unknown PLY property type {parts[1]!r}")
            props.append((parts[2], _PLY_TYPES[parts[1]]))
    names = [p[0] for p in props]
    if not {"x", "y", "z"} <= set(names):
        raise InputFileError(path, "the vertex element has no x, y, z properties")
    if fmt == "ascii":
        rows = body.decode("ascii", "replace").split("\n")[:n]
        try:
            table = np.array([r.split()[: len(props)] for r in rows], dtype=np.float64)
        except ValueError:
            raise InputFileError(path, "malformed ascii vertex rows") from None
        cols = {name: table[:, i] for i, name in enumerate(names)}
    elif fmt == "binary_little_endian":
        dtype = np.dtype([(name, "<" + t) for name, t in props])
        if len(body) < n * dtype.itemsize:
            raise InputFileError(path, f"truncated: expected {n} vertices")
        arr = np.frombuffer(body[: n * dtype.itemsize], dtype=dtype)
        cols = {name: arr[name].astype(np.float64) for name in names}
    else:
        raise InputFileError(path, f"unsupported PLY format {fmt!r} (ascii or binary_little_endian)")
    xyz = np.stack([cols["x"], cols["y"], cols["z"]], 1)
    rgb = None
    if {"red", "green", "blue"} <= set(names):
        rgb = np.stack([cols["red"], cols["green"], cols["blue"]], 1).astype(np.float32)
        if rgb.max() > 1.0:
            rgb /= 255.0
    return xyz, rgb


_PCD_TYPES = {("F", 4): "f4", ("F", 8): "f8", ("U", 1): "u1", ("U", 2): "u2", ("U", 4): "u4", ("I", 1): "i1",
              ("I", 2): "i2", ("I", 4): "i4"}


def read_pcd(path: str | Path) -> tuple[np.ndarray, np.ndarray | None]:
    """(N, 3) float64 xyz and (N, 3) float32 rgb in [0, 1] (or None) of a PCD (ascii or binary;
    colour as the packed ``rgb``/``rgba`` field of PCL)."""
    path = Path(path)
    data = path.read_bytes()
    head: dict[str, list[str]] = {}
    pos = 0
    while "DATA" not in head:
        nl = data.find(b"\n", pos)
        if nl < 0:
            raise InputFileError(path, "not a PCD file (no DATA line)")
        line = data[pos:nl].decode("ascii", "replace").strip()
        pos = nl + 1
        if line and not line.startswith("#"):
            key, *vals = line.split()
            head[key.upper()] = vals
    try:
        names, sizes, kinds = head["FIELDS"], [int(v) for v in head["SIZE"]], head["TYPE"]
        counts = [int(v) for v in head.get("COUNT", ["1"] * len(names))]
        n = int(head["POINTS"][0])
        dtype = np.dtype([(name, "<" + _PCD_TYPES[(t, sz)], (c,) if c > 1 else ())
                          for name, sz, t, c in zip(names, sizes, kinds, counts)])
    except (KeyError, ValueError, IndexError):
        raise InputFileError(path, "malformed PCD header (FIELDS/SIZE/TYPE/POINTS)") from None
    if not {"x", "y", "z"} <= set(names):
        raise InputFileError(path, "the PCD has no x, y, z fields")
    mode = head["DATA"][0].lower()
    if mode == "ascii":
        if any(c != 1 for c in counts):
            raise InputFileError(path, "ascii PCD fields with COUNT > 1 are not supported")
        rows = [r.split() for r in data[pos:].decode("ascii", "replace").split("\n") if r.strip()][:n]
        try:
            table = np.array(rows, dtype=np.float64)
        except ValueError:
            raise InputFileError(path, "malformed ascii PCD rows") from None
        arr = np.zeros(len(table), dtype=dtype)
        for i, name in enumerate(names):
            arr[name] = table[:, i]  # a packed float colour keeps its bits: float64 → float32 is exact
    elif mode == "binary":
        if len(data) - pos < n * dtype.itemsize:
            raise InputFileError(path, f"truncated: expected {n} points")
        arr = np.frombuffer(data[pos:pos + n * dtype.itemsize], dtype=dtype)
    else:
        raise InputFileError(path, f"unsupported PCD DATA {mode!r} (ascii or binary)")
    xyz = np.stack([arr["x"], arr["y"], arr["z"]], 1).astype(np.float64)
    rgb = None
    for key in ("rgb", "rgba"):
        if key in names:
            packed = np.ascontiguousarray(arr[key]).astype(np.float32 if dtype[key].kind == "f" else np.uint32)
            packed = packed.view(np.uint32)
            rgb = np.stack([(packed >> 16) & 255, (packed >> 8) & 255, packed & 255], 1).astype(np.float32) / 255.0
    return xyz, rgb


def read_cloud_file(path: str | Path, up: str = "z") -> PointCloud:
    """A cloud from ``.ply``, ``.pcd`` or ``.npz`` (houseditto), z-up world frame, validated."""
    path = Path(path)
    if not path.is_file():
        raise InputFileError(path, "no such file")
    if path.suffix == ".npz":
        c = PointCloud.load(path)
        return PointCloud(to_z_up(c.xyz, up), c.rgb, c.truth, c.meta)
    if path.suffix not in (".ply", ".pcd"):
        raise InputFileError(path, f"unsupported cloud format {path.suffix!r} (use .ply, .pcd or .npz)")
    xyz, rgb = read_ply(path) if path.suffix == ".ply" else read_pcd(path)
    if len(xyz) == 0:
        raise InputFileError(path, "the cloud has no points")
    if not np.isfinite(xyz).all():
        raise InputFileError(path, "the cloud holds NaN or infinite coordinates")
    rgb = np.full_like(xyz, 0.5, dtype=np.float32) if rgb is None else rgb
    return PointCloud(to_z_up(xyz, up), rgb, None, {"source": str(path)})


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


def to_z_up(xyz: np.ndarray, up: str) -> np.ndarray:
    if up == "z":
        return xyz
    if up == "y":
        return np.stack([xyz[:, 0], -xyz[:, 2], xyz[:, 1]], 1)
    raise ValueError(f"up must be 'z' or 'y', got {up!r}")


def load_scan(path: str | Path, up: str = "z") -> ScenePointCloud:
    """A scene cloud from ``.npz`` (houseditto), ``.ply`` or ``.pcd``, in the z-up world frame."""
    c = read_cloud_file(path, up)
    return ScenePointCloud(c.xyz, c.rgb, c.truth, c.meta)
