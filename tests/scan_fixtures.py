"""Builders of small scan files for the reader tests: PLY (any format, elements in any order), PCD
(ascii / binary / binary_compressed) and a tiny LZF compressor written from the format's description."""

from __future__ import annotations

import struct

import numpy as np

PLY_CODES = {"char": "i1", "uchar": "u1", "short": "i2", "ushort": "u2", "int": "i4", "uint": "u4",
             "float": "f4", "double": "f8"}


def ply_bytes(elements, fmt: str = "binary_little_endian") -> bytes:
    """PLY bytes of ``elements``: a list of ``(name, props, rows)`` where a prop is ``(type, name)`` or
    ``("list", count_type, item_type, name)`` and a row is a sequence of values (lists for list props)."""
    order = {"binary_little_endian": "<", "binary_big_endian": ">"}.get(fmt)
    head = ["ply", f"format {fmt} 1.0", "comment made by the tests"]
    body = bytearray()
    for name, props, rows in elements:
        head.append(f"element {name} {len(rows)}")
        head += [f"property {' '.join(p)}" for p in props]
        for row in rows:
            if order is None:
                toks = []
                for p, v in zip(props, row):
                    toks += [str(len(v)), *map(str, v)] if p[0] == "list" else [repr(v) if isinstance(v, float) else
                                                                                str(v)]
                body += (" ".join(toks) + "\n").encode()
                continue
            for p, v in zip(props, row):
                if p[0] == "list":
                    body += np.array([len(v)], order + PLY_CODES[p[1]]).tobytes()
                    body += np.asarray(v, order + PLY_CODES[p[2]]).tobytes()
                else:
                    body += np.array([v], order + PLY_CODES[p[0]]).tobytes()
    head.append("end_header")
    return ("\n".join(head) + "\n").encode() + bytes(body)


def vertex_element(xyz, rgb=None, xyz_type: str = "float", rgb_type: str = "uchar"):
    """A ``vertex`` element for :func:`ply_bytes`."""
    props = [(xyz_type, "x"), (xyz_type, "y"), (xyz_type, "z")]
    cols = [np.asarray(xyz, np.float64)[:, i] for i in range(3)]
    if rgb is not None:
        props += [(rgb_type, "red"), (rgb_type, "green"), (rgb_type, "blue")]
        cols += [np.asarray(rgb)[:, i] for i in range(3)]
    cast = {p[1]: (float if PLY_CODES[p[0]][0] == "f" else int) for p in props}
    rows = [[cast[p[1]](c[i]) for p, c in zip(props, cols)] for i in range(len(cols[0]))]
    return ("vertex", props, rows)


def lzf_compress(data: bytes, literal_only: bool = False) -> bytes:
    """An LZF stream of ``data``: greedy matches of ≥ 3 bytes found through a table of the last position
    of each 3-byte string (or literal runs only)."""
    out, lit, table, i = bytearray(), bytearray(), {}, 0

    def flush():
        for k in range(0, len(lit), 32):
            chunk = lit[k:k + 32]
            out.append(len(chunk) - 1)
            out.extend(chunk)
        lit.clear()

    while i < len(data):
        key = data[i:i + 3]
        ref = None if literal_only or len(key) < 3 else table.get(key)
        if len(key) == 3:
            table[key] = i
        if ref is not None and i - ref - 1 < 8192:
            length, longest = 3, min(264, len(data) - i)
            while length < longest and data[ref + length] == data[i + length]:
                length += 1
            flush()
            n, off = length - 2, i - ref - 1
            out += bytes([(n << 5) | (off >> 8)]) if n < 7 else bytes([(7 << 5) | (off >> 8), n - 7])
            out.append(off & 255)
            i += length
        else:
            lit.append(data[i])
            i += 1
    flush()
    return bytes(out)


def pcd_bytes(fields, mode: str = "binary", width: int | None = None, height: int = 1, viewpoint=None,
              literal_only: bool = False) -> bytes:
    """PCD bytes: ``fields`` is a list of ``(name, TYPE, SIZE, values)`` with values (N,) or (N, COUNT)."""
    cols = [np.asarray(v) for *_, v in fields]
    n = len(cols[0])
    counts = [1 if c.ndim == 1 else c.shape[1] for c in cols]
    dts = [f"<{t.lower()}{s}" for _, t, s, _ in fields]
    width = n // height if width is None else width
    head = ["# .PCD v0.7 - Point Cloud Data file format", "VERSION 0.7",
            "FIELDS " + " ".join(f[0] for f in fields), "SIZE " + " ".join(str(f[2]) for f in fields),
            "TYPE " + " ".join(f[1] for f in fields), "COUNT " + " ".join(map(str, counts)),
            f"WIDTH {width}", f"HEIGHT {height}"]
    if viewpoint is not None:
        head.append("VIEWPOINT " + " ".join(map(str, viewpoint)))
    head += [f"POINTS {n}", f"DATA {mode}"]
    text = ("\n".join(head) + "\n").encode()
    if mode == "ascii":
        rows = []
        for i in range(n):
            toks = []
            for c, d in zip(cols, dts):
                vals = np.atleast_1d(c[i]).astype(d)
                toks += [repr(float(v)) if d[1] == "f" else str(int(v)) for v in vals]
            rows.append(" ".join(toks))
        return text + ("\n".join(rows) + "\n").encode()
    if mode == "binary":
        dtype = np.dtype([(f"f{k}", d, (c,) if c > 1 else ()) for k, (d, c) in enumerate(zip(dts, counts))])
        arr = np.zeros(n, dtype)
        for k, c in enumerate(cols):
            arr[f"f{k}"] = c
        return text + arr.tobytes()
    raw = b"".join(np.ascontiguousarray(c.astype(d)).tobytes() for c, d in zip(cols, dts))
    comp = lzf_compress(raw, literal_only)
    return text + struct.pack("<II", len(comp), len(raw)) + comp


def packed_rgb(rgb_u8) -> np.ndarray:
    """(N,) float32 whose bits hold 0x00RRGGBB (PCL's packed ``rgb``)."""
    c = np.asarray(rgb_u8, np.uint32)
    return ((c[:, 0] << 16) | (c[:, 1] << 8) | c[:, 2]).astype(np.uint32).view(np.float32)
