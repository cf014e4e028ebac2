"""PLY reader: ascii, binary little- and big-endian; the ``vertex`` element wherever it lies among
the elements (elements before it, list properties included, are skipped); x, y, z of any numeric
type; colour ``red``/``green``/``blue`` (or ``diffuse_*``, ``r``/``g``/``b``) scaled by its declared
type. Every malformed header or body raises :class:`~houseditto.errors.InputFileError`."""

from __future__ import annotations

import struct
from dataclasses import dataclass

import numpy as np

from houseditto.errors import InputFileError
from houseditto.scan_io._common import (
    RawCloud,
    ascii_table,
    check_ascii_ints,
    colour_names,
    colour_type,
    data_lines,
    parse_count,
)

PLY_TYPES = {"char": "i1", "uchar": "u1", "int8": "i1", "uint8": "u1", "short": "i2", "ushort": "u2",
             "int16": "i2", "uint16": "u2", "int": "i4", "uint": "u4", "int32": "i4", "uint32": "u4",
             "float": "f4", "float32": "f4", "double": "f8", "float64": "f8"}
FORMATS = {"ascii": None, "binary_little_endian": "<", "binary_big_endian": ">"}
MAX_HEADER_BYTES = 1 << 20


@dataclass
class Prop:
    name: str
    code: str  # numpy type code of the value (the items, for a list)
    declared: str
    count_code: str | None = None  # numpy type code of a list's length; None for a scalar


@dataclass
class Element:
    name: str
    count: int
    props: list[Prop]


def parse_header(data: bytes, path) -> tuple[str, list[Element], int]:
    """(format, elements, offset of the body) of a PLY file's bytes."""
    if not data.startswith(b"ply"):
        raise InputFileError(path, "not a PLY file (no 'ply' magic)")
    pos, fmt, elements, first = 0, None, [], True
    while True:
        if pos >= len(data) or pos > MAX_HEADER_BYTES:
            raise InputFileError(path, "not a PLY file (no 'end_header' line)")
        nl = data.find(b"\n", pos)
        end = len(data) if nl < 0 else nl
        try:
            line = data[pos:end].decode("ascii").rstrip("\r")
        except UnicodeDecodeError:
            raise InputFileError(path, "the PLY header is not ASCII text") from None
        pos = end + 1
        parts = line.split()
        if first:
            if parts != ["ply"]:
                raise InputFileError(path, "not a PLY file (first line is not 'ply')")
            first = False
            continue
        if not parts or parts[0] in ("comment", "obj_info"):
            continue
        key = parts[0]
        if key == "end_header":
            if len(parts) != 1:
                raise InputFileError(path, f"malformed header line {line[:60]!r}")
            break
        if key == "format":
            if fmt is not None or len(parts) != 3:
                raise InputFileError(path, f"malformed or repeated format line {line[:60]!r}")
            if parts[1] not in FORMATS:
                raise InputFileError(path, f"unsupported PLY format {parts[1][:40]!r} "
                                           f"(ascii, binary_little_endian or binary_big_endian)")
            fmt = parts[1]
        elif key == "element":
            if len(parts) != 3:
                raise InputFileError(path, f"malformed element line {line[:60]!r} (element NAME COUNT)")
            if parts[1] == "vertex" and any(e.name == "vertex" for e in elements):
                raise InputFileError(path, f"element {parts[1][:40]!r} declared twice")
            elements.append(Element(parts[1], parse_count(path, parts[2], f"element {parts[1][:40]!r} count"), []))
        elif key == "property":
            if not elements:
                raise InputFileError(path, "property line before any element line")
            elements[-1].props.append(_property(parts, line, path, elements[-1]))
        else:
            raise InputFileError(path, f"unknown PLY header line {line[:60]!r}")
    if fmt is None:
        raise InputFileError(path, "the PLY header has no format line")
    return fmt, elements, min(pos, len(data))


def _ptype(token: str, path) -> str:
    if token not in PLY_TYPES:
        raise InputFileError(path, f"unknown PLY property type {token[:40]!r}")
    return PLY_TYPES[token]


def _property(parts: list[str], line: str, path, element: Element) -> Prop:
    if len(parts) >= 2 and parts[1] == "list":
        if len(parts) != 5:
            raise InputFileError(path, f"malformed property line {line[:60]!r} (property list COUNT ITEM NAME)")
        count_code = _ptype(parts[2], path)
        if count_code[0] == "f":
            raise InputFileError(path, f"list length type {parts[2]!r} must be an integer type")
        prop = Prop(parts[4], _ptype(parts[3], path), parts[3], count_code)
    else:
        if len(parts) != 3:
            raise InputFileError(path, f"malformed property line {line[:60]!r} (property TYPE NAME)")
        prop = Prop(parts[2], _ptype(parts[1], path), parts[1])
    if any(p.name == prop.name for p in element.props):
        raise InputFileError(path, f"property {prop.name[:40]!r} declared twice in element {element.name[:40]!r}")
    return prop


def _skip_binary(body: bytes, off: int, el: Element, order: str, path) -> int:
    """Offset just past element ``el`` starting at ``off`` in a binary body."""
    sizes = [np.dtype(p.code).itemsize for p in el.props]
    lists = [p.count_code is not None for p in el.props]
    if not any(lists):
        off += el.count * sum(sizes)
    else:
        fmts = {p.count_code: order + np.dtype(p.count_code).char for p in el.props if p.count_code}
        min_row = sum(np.dtype(p.count_code or p.code).itemsize for p in el.props)
        if el.count * min_row > len(body) - off:
            raise InputFileError(path, f"truncated: element {el.name[:40]!r} needs more bytes than the file has")
        for _ in range(el.count):
            for p, size, is_list in zip(el.props, sizes, lists):
                if is_list:
                    try:
                        (k,) = struct.unpack_from(fmts[p.count_code], body, off)
                    except struct.error:
                        raise InputFileError(path, f"truncated inside element {el.name[:40]!r}") from None
                    if k < 0:
                        raise InputFileError(path, f"negative list length {k} in element {el.name[:40]!r}")
                    off += np.dtype(p.count_code).itemsize + k * size
                else:
                    off += size
    if off > len(body):
        raise InputFileError(path, f"truncated: the file ends inside element {el.name[:40]!r}")
    return off


def read_ply_raw(data: bytes, path) -> RawCloud:
    """The vertex element of PLY bytes ``data`` as a :class:`RawCloud`."""
    fmt, elements, start = parse_header(data, path)
    body = data[start:]
    vi = next((i for i, e in enumerate(elements) if e.name == "vertex"), None)
    if vi is None:
        raise InputFileError(path, "the PLY has no vertex element")
    vertex = elements[vi]
    if any(p.count_code is not None for p in vertex.props):
        raise InputFileError(path, "list properties in the vertex element are not supported")
    names = [p.name for p in vertex.props]
    if not {"x", "y", "z"} <= set(names):
        raise InputFileError(path, "the vertex element has no x, y, z properties")
    rgb_names = colour_names(names, path)
    codes = {p.name: p.code for p in vertex.props}
    declared = {p.name: p.declared for p in vertex.props}
    n = vertex.count
    if n == 0:
        raise InputFileError(path, "the cloud has no points (element vertex 0)")
    if FORMATS[fmt] is None:
        lines = data_lines(body)
        line = sum(e.count for e in elements[:vi])
        if line + n > len(lines):
            raise InputFileError(path, f"truncated: expected {n} vertex rows after {line} rows of earlier elements")
        table = ascii_table(lines[line:line + n], len(names), path, "vertex")
        cols = {name: table[:, i] for i, name in enumerate(names)}
        for name in names:
            check_ascii_ints(cols[name], codes[name], path, name)
    else:
        order = FORMATS[fmt]
        off = 0
        for el in elements[:vi]:
            off = _skip_binary(body, off, el, order, path)
        dtype = np.dtype([(p.name, order + p.code) for p in vertex.props])
        if len(body) - off < n * dtype.itemsize:
            raise InputFileError(path, f"truncated: expected {n} vertices of {dtype.itemsize} bytes")
        arr = np.frombuffer(body, dtype=dtype, count=n, offset=off)
        cols = {name: arr[name].astype(np.float64) for name in names}
    xyz = np.stack([cols["x"], cols["y"], cols["z"]], 1)
    if rgb_names is None:
        return RawCloud(xyz)
    types = tuple(colour_type(path, c, codes[c], declared[c]) for c in rgb_names)
    return RawCloud(xyz, np.stack([cols[c] for c in rgb_names], 1), types)
