"""What the PLY and PCD parsers share: the parsed cloud before validation, colour scales by declared
type, checks of ascii numbers against their declared type, header-token parsing."""

from __future__ import annotations

import re
from dataclasses import dataclass, field

import numpy as np

from houseditto.errors import InputFileError

COLOUR_SCALES = {"u1": 255.0, "u2": 65535.0, "f4": None, "f8": None}
"""Declared colour type → divisor into [0, 1] (None: stored in [0, 1] already)."""
_UINT = re.compile(r"\d{1,18}")


@dataclass
class RawCloud:
    """A parsed, not yet validated cloud: ``xyz`` (N, 3) float64 in the file's frame, possibly
    non-finite; ``colour`` (N, 3) float64 raw channel values or None; ``colour_types`` the declared
    numpy type code of each channel (``u1``, ``u2``, ``f4``, ``f8``); ``viewpoints`` (V, 3) float64
    camera positions the file states, in the file's frame (None when it says nothing)."""

    xyz: np.ndarray
    colour: np.ndarray | None = None
    colour_types: tuple[str, ...] = ()
    viewpoints: np.ndarray | None = None
    meta: dict = field(default_factory=dict)


def colour_type(path, name: str, code: str, declared: str) -> str:
    """Check that a colour channel's declared type is one whose scale is known."""
    if code not in COLOUR_SCALES:
        raise InputFileError(path, f"colour {name!r} is declared {declared}; colours must be uchar (0–255), "
                                   f"ushort (0–65535) or float (0–1)")
    return code


def colour_to_unit(raw: np.ndarray, types: tuple[str, ...], path) -> np.ndarray:
    """(N, 3) float32 in [0, 1] from raw channel values, each scaled by its declared type; a value
    outside the type's range (a NaN, a negative, 300 for a uchar, 1.5 for a float) is refused."""
    out = np.empty(raw.shape, dtype=np.float32)
    for c, code in enumerate(types):
        v = raw[:, c]
        scale = COLOUR_SCALES[code]
        if not np.isfinite(v).all():
            raise InputFileError(path, "colour holds NaN or infinite values")
        top = 1.0 if scale is None else scale
        if v.size and (v.min() < 0 or v.max() > top):
            bad = v[(v < 0) | (v > top)][0]
            kind = "float colours must lie in [0, 1]" if scale is None else f"{code} colours lie in [0, {top:.0f}]"
            raise InputFileError(path, f"colour value {bad:g} is out of range ({kind})")
        if scale is not None and (np.floor(v) != v).any():
            raise InputFileError(path, f"colour values declared {code} must be integers")
        out[:, c] = v if scale is None else v / scale
    return out


def check_ascii_ints(values: np.ndarray, code: str, path, name: str) -> None:
    """Ascii values of a property declared with integer type ``code`` must be integers in its range."""
    dt = np.dtype(code)
    if dt.kind not in "iu" or values.size == 0:
        return
    info = np.iinfo(dt)
    if not np.isfinite(values).all() or (np.floor(values) != values).any():
        raise InputFileError(path, f"property {name!r} is declared an integer type but holds a non-integer value")
    if values.min() < info.min or values.max() > info.max:
        raise InputFileError(path, f"property {name!r} holds a value outside the range of its type {code}")


def parse_count(path, token: str, what: str) -> int:
    """A non-negative decimal integer header token (no sign, no underscores, at most 18 digits)."""
    if not _UINT.fullmatch(token):
        raise InputFileError(path, f"{what} must be a non-negative integer, got {token[:40]!r}")
    return int(token)


def ascii_table(lines: list[bytes], ncols: int, path, what: str) -> np.ndarray:
    """(len(lines), ncols) float64 from ascii rows of exactly ``ncols`` numbers each."""
    rows = [ln.split() for ln in lines]
    for i, r in enumerate(rows):
        if len(r) != ncols:
            raise InputFileError(path, f"{what} row {i} has {len(r)} values, expected {ncols}")
    if not rows:
        return np.zeros((0, ncols))
    try:
        with np.errstate(all="ignore"):
            return np.array(rows, dtype=np.float64).reshape(len(rows), ncols)
    except (ValueError, OverflowError):
        raise InputFileError(path, f"{what} rows hold a value that is not a number") from None


def data_lines(body: bytes) -> list[bytes]:
    """The non-blank lines of an ascii data section."""
    return [ln for ln in body.splitlines() if ln.strip()]


def colour_names(names: list[str], path) -> tuple[str, str, str] | None:
    """The names of the three colour channels among ``names`` (red/green/blue, diffuse_*, r/g/b);
    None when there is no colour; one or two of a triple is an error."""
    for triple in (("red", "green", "blue"), ("diffuse_red", "diffuse_green", "diffuse_blue"), ("r", "g", "b")):
        present = [t for t in triple if t in names]
        if len(present) == 3:
            return triple
        if present:
            raise InputFileError(path, f"incomplete colour: has {present} but not all of {list(triple)}")
    return None
