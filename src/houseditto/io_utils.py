"""File plumbing shared by every reader and writer.

* Atomic writes: write to a temporary file beside the target, then rename over it.
* Safe reads: :func:`checked_path` refuses absurd paths, :func:`read_file_bytes` turns every OS error
  into an :class:`~houseditto.errors.InputFileError`.
* Strict JSON: :func:`parse_json` bounds nesting depth and integer size; the ``as_*`` validators and
  :func:`require_keys` check a parsed document without coercion (a bool is not a number, ``"1"`` is
  not a number, an unknown key is an error). Each takes the file ``path`` (named in the error) and a
  ``what``/``where`` that says which value is wrong, e.g. ``"interaction 3.contact_before"``.
"""

from __future__ import annotations

import json
import math
import os
import re
import tempfile
from collections.abc import Iterable
from pathlib import Path

import numpy as np

from houseditto.errors import InputFileError

MAX_PATH_CHARS = 4096
"""Longest path accepted (Linux PATH_MAX); longer ones are refused before the OS sees them."""
MAX_JSON_BYTES = 256 * 1024 * 1024
MAX_JSON_DEPTH = 64
"""Deepest nesting of arrays/objects accepted in a JSON document."""
MAX_JSON_INT_DIGITS = 40
FLOAT32_MAX = float(np.finfo(np.float32).max)


# --- atomic writes -------------------------------------------------------------------------------
def atomic_write_bytes(path: str | Path, data: bytes) -> None:
    """Write ``data`` to ``path`` so that readers see either the old file or the whole new one."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def atomic_write_png(path: str | Path, fig, dpi: int = 110) -> Path:
    """Render a matplotlib figure to ``path`` as PNG (atomically) and close it."""
    import io

    import matplotlib.pyplot as plt

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    plt.close(fig)
    atomic_write_bytes(path, buf.getvalue())
    return Path(path)


def atomic_write_text(path: str | Path, text: str) -> None:
    atomic_write_bytes(path, text.encode("utf-8"))


def atomic_write_json(path: str | Path, obj) -> None:
    atomic_write_text(path, json.dumps(obj, indent=2, sort_keys=False) + "\n")


def atomic_save_npz(path: str | Path, **arrays: np.ndarray) -> None:
    """Compressed ``.npz`` written atomically (the name is used as given, no suffix added)."""
    import io

    buf = io.BytesIO()
    np.savez_compressed(buf, **arrays)
    atomic_write_bytes(path, buf.getvalue())


# --- safe reads ----------------------------------------------------------------------------------
def short(text, limit: int = 120) -> str:
    """``text`` (any value, as ``str``) cut to ``limit`` characters, on one line, for error messages."""
    s = str(text).replace("\n", "\\n").replace("\r", "\\r")
    return s if len(s) <= limit else s[: limit - 1] + "…"


def checked_path(path) -> Path:
    """``path`` as a :class:`Path`, refused (``InputFileError``) when it is not a path, holds a NUL byte
    or is longer than :data:`MAX_PATH_CHARS` characters."""
    if isinstance(path, bytes):
        path = os.fsdecode(path)
    if not isinstance(path, str | os.PathLike):
        raise InputFileError(short(repr(path)), f"a path must be a string, got {type(path).__name__}")
    text = os.fspath(path)
    if not isinstance(text, str):
        text = os.fsdecode(text)
    if len(text) > MAX_PATH_CHARS:
        raise InputFileError(short(text, 80), f"path is {len(text)} characters long (limit {MAX_PATH_CHARS})")
    if "\x00" in text:
        raise InputFileError(short(text), "path holds a NUL character")
    if not text:
        raise InputFileError("''", "empty path")
    return Path(text)


def path_in_file(text, path, what: str) -> Path:
    """A path written in file ``path`` (as its ``what``), checked like :func:`checked_path`; the error
    names the file that holds it."""
    try:
        return checked_path(text)
    except InputFileError as exc:
        raise InputFileError(path, f"{what}: {exc.problem} ({short(exc.path, 60)})") from None


def is_file(path: Path) -> bool:
    """``path.is_file()`` that answers False instead of raising on an unusable path."""
    try:
        return path.is_file()
    except (OSError, ValueError):
        return False


def is_dir(path: Path) -> bool:
    """``path.is_dir()`` that answers False instead of raising on an unusable path."""
    try:
        return path.is_dir()
    except (OSError, ValueError):
        return False


def read_file_bytes(path, missing: str = "no such file", max_bytes: int | None = None) -> bytes:
    """The bytes of ``path``; a missing file, a folder, a permission problem or a file larger than
    ``max_bytes`` raise :class:`InputFileError` naming the file."""
    path = checked_path(path)
    try:
        if max_bytes is not None and path.stat().st_size > max_bytes:
            raise InputFileError(path, f"file is larger than {max_bytes} bytes")
        return path.read_bytes()
    except FileNotFoundError:
        raise InputFileError(path, missing) from None
    except IsADirectoryError:
        raise InputFileError(path, "is a folder, not a file") from None
    except OSError as exc:
        raise InputFileError(path, f"cannot read ({exc.strerror or exc.__class__.__name__})") from None


def is_inside(folder: Path, p: Path) -> bool:
    """``p`` lies inside ``folder`` once both are resolved (``..`` and symbolic links followed)."""
    try:
        Path(p).resolve().relative_to(Path(folder).resolve())
    except (ValueError, OSError, RuntimeError):
        return False
    return True


def resolve_inside(root: Path, rel: str, path, what: str, confine: bool) -> Path:
    """``rel`` (a path written in file ``path``) resolved against folder ``root``. With ``confine``
    an absolute path, or one that leaves ``root`` (``..``, a link pointing out), is refused."""
    p = path_in_file(rel, path, what)
    if confine and p.is_absolute():
        raise InputFileError(path, f"{what}: absolute path {short(rel)!r} is not allowed (paths are confined "
                                   f"to the scene folder)")
    full = p if p.is_absolute() else root / p
    if confine and not is_inside(root, full):
        raise InputFileError(path, f"{what}: path {short(rel)!r} leaves the scene folder {root}")
    return full


# --- strict JSON ---------------------------------------------------------------------------------
_STRING = re.compile(rb'"(?:[^"\\]|\\.)*"', re.DOTALL)


def json_depth(data: bytes) -> int:
    """Deepest nesting of ``[``/``{`` in JSON text ``data`` (brackets inside strings not counted)."""
    stripped = _STRING.sub(b'""', data)
    arr = np.frombuffer(stripped, dtype=np.uint8)
    step = np.isin(arr, (0x5B, 0x7B)).astype(np.int32) - np.isin(arr, (0x5D, 0x7D)).astype(np.int32)
    return int(np.cumsum(step).max(initial=0))


def _parse_int(text: str) -> int:
    if len(text.lstrip("-")) > MAX_JSON_INT_DIGITS:
        raise ValueError(f"an integer of {len(text)} digits (limit {MAX_JSON_INT_DIGITS})")
    return int(text)


def parse_json(data: bytes | str, path):
    """The JSON value in ``data``; not UTF-8, not JSON, nested deeper than :data:`MAX_JSON_DEPTH` or an
    integer longer than :data:`MAX_JSON_INT_DIGITS` digits raise :class:`InputFileError`. ``NaN`` and
    ``Infinity`` parse (as Python's json does) and are refused later by the validators."""
    if isinstance(data, str):
        data = data.encode("utf-8", "surrogatepass")
    if json_depth(data) > MAX_JSON_DEPTH:
        raise InputFileError(path, f"not valid JSON (nested deeper than {MAX_JSON_DEPTH} levels)")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        raise InputFileError(path, "not valid JSON (not UTF-8 text)") from None
    try:
        return json.loads(text, parse_int=_parse_int)
    except json.JSONDecodeError as exc:
        raise InputFileError(path, f"not valid JSON ({exc.msg}, line {exc.lineno} column {exc.colno})") from None
    except (ValueError, RecursionError) as exc:
        raise InputFileError(path, f"not valid JSON ({short(exc)})") from None


def read_json(path, missing: str = "no such file"):
    """The JSON value stored in file ``path`` (see :func:`parse_json`)."""
    path = checked_path(path)
    return parse_json(read_file_bytes(path, missing, MAX_JSON_BYTES), path)


def read_json_document(path: str | Path, format_version: int, missing: str = "no such file") -> dict:
    """A JSON object with ``format_version`` equal to ``format_version``; every problem (missing,
    not JSON, not an object, another version) raises :class:`~houseditto.errors.InputFileError`."""
    path = checked_path(path)
    doc = read_json(path, missing)
    if not isinstance(doc, dict):
        raise InputFileError(path, "must hold a JSON object")
    version = doc.get("format_version")
    if type(version) is not int or version != format_version:
        raise InputFileError(path, f"format_version {short(repr(version))} is not supported (use {format_version})")
    return doc


def _kind(value) -> str:
    return {bool: "a boolean", str: "a string", list: "a list", dict: "an object", type(None): "null",
            int: "an integer", float: "a number"}.get(type(value), type(value).__name__)


def _at(where: str, what: str) -> str:
    return f"{where}.{what}" if where and what else (where or what)


def require_keys(doc, path, required: Iterable[str] = (), optional: Iterable[str] = (), where: str = "") -> dict:
    """``doc`` itself, checked to be a JSON object holding every key of ``required`` and no key outside
    ``required`` ∪ ``optional`` (a typo is an error, not silently ignored)."""
    required, optional = list(required), list(optional)
    label = where or "the document"
    if not isinstance(doc, dict):
        raise InputFileError(path, f"{label} must be a JSON object, got {_kind(doc)}")
    missing = [k for k in required if k not in doc]
    if missing:
        raise InputFileError(path, f"{label}: missing required key(s) {missing}")
    unknown = sorted(k for k in doc if k not in required and k not in optional)
    if unknown:
        head = f"{where}: unknown key(s)" if where else "unknown top-level key(s)"
        raise InputFileError(path, f"{head} {[short(k, 40) for k in unknown[:5]]}; allowed: "
                                   f"{sorted(required + optional)}")
    return doc


def as_finite_float(value, path, what: str, *, minimum: float | None = None, positive: bool = False,
                    maximum: float | None = None) -> float:
    """A JSON number (int or float, never bool or string) as a finite ``float`` within the bounds."""
    if type(value) not in (int, float):
        raise InputFileError(path, f"{what} must be a number, got {_kind(value)} {short(repr(value), 40)}")
    try:
        out = float(value)
    except OverflowError:
        out = math.inf
    if not math.isfinite(out):
        raise InputFileError(path, f"{what} holds NaN or infinite values: {short(repr(value), 40)}")
    if positive and not out > 0:
        raise InputFileError(path, f"{what} must be a positive number, got {out!r}")
    if minimum is not None and out < minimum:
        raise InputFileError(path, f"{what} must be ≥ {minimum}, got {out!r}")
    if maximum is not None and out > maximum:
        raise InputFileError(path, f"{what} must be ≤ {maximum}, got {out!r}")
    return out


def as_int(value, path, what: str, *, minimum: int | None = None, maximum: int | None = None) -> int:
    """A JSON integer (never bool, float or string) within the bounds."""
    if type(value) is not int:
        raise InputFileError(path, f"{what} must be an integer, got {_kind(value)} {short(repr(value), 40)}")
    if (minimum is not None and value < minimum) or (maximum is not None and value > maximum):
        raise InputFileError(path, f"{what} must lie in [{minimum}, {maximum}], got {value}")
    return value


def as_bool(value, path, what: str) -> bool:
    if type(value) is not bool:
        raise InputFileError(path, f"{what} must be true or false, got {_kind(value)} {short(repr(value), 40)}")
    return value


def as_str(value, path, what: str, *, nonempty: bool = False, max_chars: int = 10_000,
           choices: Iterable[str] | None = None) -> str:
    """A JSON string, optionally non-empty or one of ``choices``."""
    if type(value) is not str:
        raise InputFileError(path, f"{what} must be a string, got {_kind(value)} {short(repr(value), 40)}")
    if nonempty and not value:
        raise InputFileError(path, f"{what} must be a non-empty string")
    if len(value) > max_chars:
        raise InputFileError(path, f"{what} is {len(value)} characters long (limit {max_chars})")
    if choices is not None and value not in (choices := list(choices)):
        raise InputFileError(path, f"{what} must be one of {choices}, got {short(repr(value), 40)}")
    return value


def as_list(value, path, what: str, *, nonempty: bool = False, length: int | None = None) -> list:
    if type(value) is not list:
        raise InputFileError(path, f"{what} must be a list, got {_kind(value)} {short(repr(value), 40)}")
    if nonempty and not value:
        raise InputFileError(path, f"{what} must be a non-empty list")
    if length is not None and len(value) != length:
        raise InputFileError(path, f"{what} must be a list of {length} numbers, got {len(value)} items")
    return value


def as_vector(value, path, what: str, n: int) -> np.ndarray:
    """A list of exactly ``n`` JSON numbers as an (n,) float64 array, every value finite."""
    if type(value) is not list or len(value) != n:
        raise InputFileError(path, f"{what} must be a list of {n} numbers, got {short(repr(value), 60)}")
    return np.array([as_finite_float(v, path, f"{what}[{i}]") for i, v in enumerate(value)], dtype=np.float64)


def as_vec3(value, path, what: str) -> np.ndarray:
    """``[x, y, z]`` as a (3,) float64 array (see :func:`as_vector`)."""
    return as_vector(value, path, what, 3)


def unit_or_none(v: np.ndarray, min_norm: float = 1e-9) -> np.ndarray | None:
    """``v`` scaled to unit length without overflow, or None when it is zero, too short or not finite."""
    v = np.asarray(v, dtype=np.float64)
    if not np.isfinite(v).all():
        return None
    big = float(np.abs(v).max(initial=0.0))
    if big == 0.0:
        return None
    scaled = v / big
    norm = float(np.linalg.norm(scaled)) * big
    if not norm >= min_norm:
        return None
    return scaled / np.linalg.norm(scaled)


def as_unit_vector(value, path, what: str, n: int = 3, name: str = "vector") -> np.ndarray:
    """A list of ``n`` finite numbers that can be normalised (norm ≥ 1e-9), returned with unit length."""
    u = unit_or_none(as_vector(value, path, what, n))
    if u is None:
        raise InputFileError(path, f"{what} is a zero {name}: {short(repr(value), 60)}")
    return u


def as_points(value, path, what: str, *, nonempty: bool = True) -> np.ndarray:
    """``[[x, y, z], ...]`` as an (M, 3) float64 array."""
    items = as_list(value, path, what, nonempty=nonempty)
    return np.array([as_vec3(v, path, f"{what}[{i}]") for i, v in enumerate(items)], dtype=np.float64).reshape(-1, 3)


def as_float32_array(a: np.ndarray, path, what: str) -> np.ndarray:
    """``a`` as float32, refused when a value is not finite or does not fit float32 (1e39 would
    become inf)."""
    a = np.asarray(a, dtype=np.float64)
    if not np.isfinite(a).all():
        raise InputFileError(path, f"{what} holds NaN or infinite values")
    if a.size and float(np.abs(a).max()) > FLOAT32_MAX:
        raise InputFileError(path, f"{what} holds values beyond the float32 range (|v| ≤ {FLOAT32_MAX:.4g})")
    return a.astype(np.float32)


def finite_points(xyz: np.ndarray, path) -> np.ndarray:
    """(N,) bool mask of the rows of ``xyz`` (N, 3) whose coordinates are all finite. Organised scans
    (RealSense, PCL) mark missing depth with NaN points: those rows are to be dropped, not the cloud;
    a warning on the ``houseditto`` logger says how many. No finite row at all is an error."""
    import logging

    keep = np.isfinite(xyz).all(axis=1)
    dropped = int(len(keep) - keep.sum())
    if len(keep) == 0:
        raise InputFileError(path, "the cloud has no points")
    if dropped == len(keep):
        raise InputFileError(path, f"all {dropped} points have NaN or infinite coordinates")
    if dropped:
        logging.getLogger("houseditto").warning("%s: dropped %d of %d points with NaN or infinite coordinates",
                                                path, dropped, len(keep))
    return keep
