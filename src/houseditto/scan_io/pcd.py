"""PCD reader (PCL's format, v0.7): ``DATA ascii``, ``binary`` and ``binary_compressed`` (LZF,
fields stored column-wise); x, y, z of any numeric type; colour as PCL's packed ``rgb``/``rgba``
(4-byte float or uint holding 0x(AA)RRGGBB) or as separate ``r``/``g``/``b`` fields scaled by their
declared type; ``VIEWPOINT`` (tx ty tz qw qx qy qz) gives the sensor position, returned as the
cloud's viewpoint. Every malformed header or body raises :class:`~houseditto.errors.InputFileError`."""

from __future__ import annotations

import logging

import numpy as np

from houseditto.errors import InputFileError
from houseditto.io_utils import unit_or_none
from houseditto.scan_io._common import (
    RawCloud,
    ascii_table,
    check_ascii_ints,
    colour_names,
    colour_type,
    data_lines,
    parse_count,
)
from houseditto.scan_io.lzf import LZFError, lzf_decompress

PCD_TYPES = {("F", 4): "f4", ("F", 8): "f8", ("U", 1): "u1", ("U", 2): "u2", ("U", 4): "u4", ("U", 8): "u8",
             ("I", 1): "i1", ("I", 2): "i2", ("I", 4): "i4", ("I", 8): "i8"}
KEYS = ("VERSION", "FIELDS", "SIZE", "TYPE", "COUNT", "WIDTH", "HEIGHT", "VIEWPOINT", "POINTS", "DATA")
DEFAULT_VIEWPOINT = (0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0)
MAX_HEADER_LINES = 10_000


def parse_header(data: bytes, path) -> tuple[dict[str, list[str]], int]:
    """(header key → value tokens, offset of the data) of a PCD file's bytes."""
    head: dict[str, list[str]] = {}
    pos = 0
    for _ in range(MAX_HEADER_LINES):
        if pos >= len(data):
            break
        nl = data.find(b"\n", pos)
        end = len(data) if nl < 0 else nl
        try:
            line = data[pos:end].decode("ascii").strip()
        except UnicodeDecodeError:
            raise InputFileError(path, "not a PCD file (the header is not ASCII text)") from None
        pos = end + 1
        if not line or line.startswith("#"):
            continue
        key, *vals = line.split()
        key = key.upper()
        if key not in KEYS:
            raise InputFileError(path, f"not a PCD file (unknown header line {line[:60]!r})")
        if key in head:
            raise InputFileError(path, f"header line {key} appears twice")
        head[key] = vals
        if key == "DATA":
            return head, min(pos, len(data))
    raise InputFileError(path, "not a PCD file (no DATA line)")


def _one(head, key, path) -> str:
    vals = head.get(key)
    if vals is None:
        raise InputFileError(path, f"the PCD header has no {key} line")
    if len(vals) != 1:
        raise InputFileError(path, f"{key} must hold one value, got {len(vals)}")
    return vals[0]


def _layout(head, path) -> tuple[list[str], list[str], list[int]]:
    """Field names (padding ``_`` fields renamed unique), numpy type codes and counts."""
    names = head.get("FIELDS") or []
    if not names:
        raise InputFileError(path, "the PCD header has no FIELDS")
    for key in ("SIZE", "TYPE") + (("COUNT",) if "COUNT" in head else ()):
        if key not in head:
            raise InputFileError(path, f"the PCD header has no {key} line")
        if len(head[key]) != len(names):
            raise InputFileError(path, f"{key} lists {len(head[key])} values for {len(names)} FIELDS")
    sizes = [parse_count(path, v, "SIZE") for v in head["SIZE"]]
    counts = [parse_count(path, v, "COUNT") for v in head.get("COUNT", ["1"] * len(names))]
    codes = []
    for name, t, sz, c in zip(names, head["TYPE"], sizes, counts):
        if (t, sz) not in PCD_TYPES:
            raise InputFileError(path, f"field {name[:40]!r}: TYPE {t[:8]!r} with SIZE {sz} is not supported")
        if not 1 <= c <= 1_000_000:
            raise InputFileError(path, f"field {name[:40]!r}: COUNT {c} must lie in [1, 1000000]")
        codes.append(PCD_TYPES[(t, sz)])
    unique = [f"_pad{i}" if n == "_" else n for i, n in enumerate(names)]
    if len(set(unique)) != len(unique):
        raise InputFileError(path, "FIELDS names a field twice")
    return unique, codes, counts


def _viewpoint(head, path) -> np.ndarray | None:
    if "VIEWPOINT" not in head:
        return None
    vals = head["VIEWPOINT"]
    try:
        vp = [float(v) for v in vals]
    except ValueError:
        vp = []
    if len(vp) != 7 or not all(np.isfinite(vp)):
        raise InputFileError(path, "VIEWPOINT must be 7 finite numbers (tx ty tz qw qx qy qz)")
    if unit_or_none(np.asarray(vp[3:])) is None:
        raise InputFileError(path, "VIEWPOINT holds a zero quaternion")
    return np.asarray(vp[:3], dtype=np.float64)[None]


def _columns_ascii(body, names, codes, counts, n, path) -> dict[str, np.ndarray]:
    lines = data_lines(body)
    if len(lines) != n:
        raise InputFileError(path, f"POINTS says {n} points but the ascii data has {len(lines)} rows")
    table = ascii_table(lines, sum(counts), path, "ascii PCD")
    cols, off = {}, 0
    for name, code, c in zip(names, codes, counts):
        col = table[:, off:off + c] if c > 1 else table[:, off]
        off += c
        if name in ("rgb", "rgba") and code == "f4":  # packed colour: keep the float's bits
            with np.errstate(all="ignore"):
                col = col.astype(np.float32)
        else:
            check_ascii_ints(col, code, path, name)
            col = col.astype(code) if np.dtype(code).kind in "iu" else col
        cols[name] = col
    return cols


def _columns_binary(body, names, codes, counts, n, path) -> dict[str, np.ndarray]:
    dtype = np.dtype([(name, "<" + code, (c,) if c > 1 else ()) for name, code, c in zip(names, codes, counts)])
    need = n * dtype.itemsize
    if len(body) < need:
        raise InputFileError(path, f"truncated: {n} points need {need} bytes, the data has {len(body)}")
    if len(body) > need:
        logging.getLogger("houseditto").warning("%s: %d bytes after the %d points ignored", path,
                                                len(body) - need, n)
    arr = np.frombuffer(body, dtype=dtype, count=n)
    return {name: arr[name] for name in names}


def _columns_compressed(body, names, codes, counts, n, path) -> dict[str, np.ndarray]:
    if len(body) < 8:
        raise InputFileError(path, "truncated: binary_compressed data has no size words")
    packed, raw = (int(v) for v in np.frombuffer(body, "<u4", count=2))
    sizes = [np.dtype(code).itemsize * c for code, c in zip(codes, counts)]
    if raw != n * sum(sizes):
        raise InputFileError(path, f"binary_compressed data declares {raw} bytes; {n} points need {n * sum(sizes)}")
    if raw > 90 * packed + 64:  # an LZF run of 3 bytes yields at most 264: no stream expands more
        raise InputFileError(path, f"corrupt binary_compressed data ({packed} bytes cannot hold {raw})")
    if len(body) - 8 < packed:
        raise InputFileError(path, f"truncated: {packed} compressed bytes declared, {len(body) - 8} present")
    try:
        flat = lzf_decompress(body[8:8 + packed], raw)
    except LZFError as exc:
        raise InputFileError(path, f"corrupt binary_compressed data ({exc})") from None
    cols, off = {}, 0
    for name, code, c, size in zip(names, codes, counts, sizes):
        col = np.frombuffer(flat, "<" + code, count=n * c, offset=off)
        cols[name] = col.reshape(n, c) if c > 1 else col
        off += n * size
    return cols


def read_pcd_raw(data: bytes, path) -> RawCloud:
    """PCD bytes ``data`` as a :class:`RawCloud`."""
    head, start = parse_header(data, path)
    names, codes, counts = _layout(head, path)
    width = parse_count(path, _one(head, "WIDTH", path), "WIDTH")
    height = parse_count(path, _one(head, "HEIGHT", path), "HEIGHT")
    n = parse_count(path, _one(head, "POINTS", path), "POINTS") if "POINTS" in head else width * height
    if n != width * height:
        raise InputFileError(path, f"POINTS {n} is not WIDTH × HEIGHT = {width} × {height}")
    if n == 0:
        raise InputFileError(path, "the cloud has no points (POINTS 0)")
    kind = dict(zip(names, codes))
    count = dict(zip(names, counts))
    if not {"x", "y", "z"} <= set(names):
        raise InputFileError(path, "the PCD has no x, y, z fields")
    if any(count[a] != 1 for a in "xyz"):
        raise InputFileError(path, "x, y, z must have COUNT 1")
    viewpoints = _viewpoint(head, path)
    mode = _one(head, "DATA", path).lower()
    readers = {"ascii": _columns_ascii, "binary": _columns_binary, "binary_compressed": _columns_compressed}
    if mode not in readers:
        raise InputFileError(path, f"unsupported PCD DATA {mode[:40]!r} (ascii, binary or binary_compressed)")
    cols = readers[mode](data[start:], names, codes, counts, n, path)
    xyz = np.stack([np.asarray(cols[a], dtype=np.float64) for a in "xyz"], 1)
    meta = {}
    if viewpoints is not None and tuple(float(v) for v in head["VIEWPOINT"]) == DEFAULT_VIEWPOINT:
        meta["viewpoint_is_default"] = True
    colour, types = _colour(cols, kind, count, path)
    return RawCloud(xyz, colour, types, viewpoints, meta)


def _colour(cols, kind, count, path) -> tuple[np.ndarray | None, tuple[str, ...]]:
    packed_key = next((k for k in ("rgb", "rgba") if k in cols), None)
    if packed_key is not None:
        if kind[packed_key] not in ("f4", "u4") or count[packed_key] != 1:
            raise InputFileError(path, f"field {packed_key!r} must be one packed 4-byte float or uint (TYPE F or U, "
                                       f"SIZE 4, COUNT 1)")
        bits = np.ascontiguousarray(cols[packed_key]).view(np.uint32)
        channels = np.stack([(bits >> 16) & 255, (bits >> 8) & 255, bits & 255], 1).astype(np.float64)
        return channels, ("u1", "u1", "u1")
    triple = colour_names(list(cols), path)
    if triple is None:
        return None, ()
    if any(count[c] != 1 for c in triple):
        raise InputFileError(path, "colour fields must have COUNT 1")
    types = tuple(colour_type(path, c, kind[c], kind[c]) for c in triple)
    return np.stack([np.asarray(cols[c], dtype=np.float64) for c in triple], 1), types
