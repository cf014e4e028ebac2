"""Where a benchmark result came from, in a form that is the same on every checkout.

The **config digest** keys resumption and the aggregate: SHA-256 of the benchmark config with every
weight-file path replaced by a *portable name* and the SHA-256 of the file's bytes. A portable name
never holds an absolute path: ``houseditto/checkpoints/NAME`` for a shipped checkpoint (wherever the
package is installed or checked out), the path relative to the repository root (the nearest folder
above holding ``pyproject.toml``) for a file in a checkout, else the file's name. The digest also
holds the **source digest** (:func:`source_digest`, the bytes of the package's Python files): results
are the code's as much as the settings'. So another checkout of the same code computes the same
digest and resumes the committed per-scene results, and new code, new weights (same path, new
bytes) or new settings recompute.
"""

from __future__ import annotations

import functools
import hashlib
import json
import os
import platform
import subprocess
from dataclasses import asdict
from datetime import UTC, datetime
from pathlib import Path

RESULT_FORMAT = 2
"""Version of the per-scene result schema (part of the digest: results of an older schema recompute)."""


def portable_name(path: str | Path) -> str:
    """A location-independent name of a weight file (module docstring)."""
    from houseditto.weights import PACKAGED_WEIGHTS

    p = Path(path).resolve()
    if p.is_relative_to(PACKAGED_WEIGHTS):
        return f"houseditto/checkpoints/{p.relative_to(PACKAGED_WEIGHTS).as_posix()}"
    for parent in p.parents:
        if (parent / "pyproject.toml").is_file():
            return p.relative_to(parent).as_posix()
    return p.name


def _is_weight_path(v) -> bool:
    return isinstance(v, str) and v.endswith(".pt")


def _portable(value):
    """``value`` (an ``asdict`` tree) with every ``*.pt`` path a ``{"name", "sha256"}`` (sha256 '' when absent)."""
    from houseditto.weights import sha256_of

    if _is_weight_path(value):
        return {"name": portable_name(value), "sha256": sha256_of(value) if Path(value).is_file() else ""}
    if isinstance(value, dict):
        return {k: _portable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_portable(v) for v in value]
    return value


def source_digest(root: str | Path | None = None) -> str:
    """SHA-256 (hex) of the package's Python sources: every ``*.py`` under ``root`` (default: the
    installed ``houseditto/``, read once per process — the code this process runs), by relative path
    and bytes, in path order (the same wherever it is installed or checked out)."""
    return _installed_source_digest() if root is None else _tree_digest(Path(root))


@functools.cache
def _installed_source_digest() -> str:
    import houseditto

    return _tree_digest(Path(houseditto.__file__).parent)


def _tree_digest(root: Path) -> str:
    h = hashlib.sha256()
    for f in sorted(root.rglob("*.py"), key=lambda p: p.relative_to(root).as_posix()):
        h.update(f.relative_to(root).as_posix().encode() + b"\0" + f.read_bytes() + b"\0")
    return h.hexdigest()


def portable_config(cfg) -> dict:
    """The benchmark config as JSON-able data with weights as portable names and content digests,
    and the :func:`source_digest` of the code that runs it."""
    return {"result_format": RESULT_FORMAT, "source": source_digest(), "config": _portable(asdict(cfg))}


def config_digest(cfg) -> str:
    """SHA-256 (hex) of :func:`portable_config`: the key a stored per-scene result is reused under."""
    text = json.dumps(portable_config(cfg), sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()


def weight_digests(cfg) -> dict[str, dict]:
    """``{config field path: {"name", "sha256"}}`` of every weight file the config names."""
    out: dict[str, dict] = {}

    def walk(d, prefix: str) -> None:
        for k, v in d.items():
            if isinstance(v, dict) and set(v) == {"name", "sha256"}:
                out[prefix + k] = v
            elif isinstance(v, dict):
                walk(v, f"{prefix}{k}.")

    walk(portable_config(cfg)["config"], "")
    return out


def git_commit() -> str:
    """``git rev-parse HEAD`` of the checkout holding this package ('' when not a git checkout)."""
    try:
        r = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True, timeout=5,
                           cwd=Path(__file__).parent)
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], capture_output=True,
                               text=True, timeout=5, cwd=Path(__file__).parent).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return ""
    sha = r.stdout.strip() if r.returncode == 0 else ""
    return f"{sha}+dirty" if sha and dirty else sha


def provenance(cfg, command: str, source: str, executor: str) -> dict:
    """What every per-scene result carries beside its numbers: the digest, the weights, commit,
    machine, command, scene source, executor and date (UTC, ISO 8601)."""
    from houseditto import __version__

    return {"config_digest": config_digest(cfg), "source_digest": source_digest(), "weights": weight_digests(cfg),
            "commit": git_commit(),
            "version": __version__, "machine": f"{platform.machine()} {platform.system()}, {os.cpu_count()} CPUs, "
            f"python {platform.python_version()}",
            "command": command, "source": source, "executor": executor,
            "date": datetime.now(UTC).isoformat(timespec="seconds")}
