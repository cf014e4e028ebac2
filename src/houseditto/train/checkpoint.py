"""Checkpoints (resumable training state) and shipped weights (checksummed, ``weights_only`` loading).

A checkpoint is a ``torch.save`` dict: ``model`` (state dict), ``optimizer``, ``epoch`` (finished
epochs), ``config`` (JSON-able training + model config), ``history`` (per-epoch metrics).
Shipped weights live in ``weights/`` beside ``SHA256SUMS``; :func:`load_checked` refuses a file
whose checksum does not match.
"""

from __future__ import annotations

import hashlib
import io
from dataclasses import fields
from pathlib import Path

from houseditto.errors import InputFileError
from houseditto.io_utils import atomic_write_bytes

WEIGHTS_DIR = Path(__file__).resolve().parents[3] / "weights"


def sha256_of(path: str | Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def save_checkpoint(path: str | Path, state: dict) -> None:
    import torch

    buf = io.BytesIO()
    torch.save(state, buf)
    atomic_write_bytes(path, buf.getvalue())


def load_checkpoint(path: str | Path) -> dict:
    """Load a checkpoint with ``weights_only=True`` (no code runs from the file)."""
    import torch

    path = Path(path)
    if not path.is_file():
        raise InputFileError(path, "no such checkpoint")
    try:
        return torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:
        raise InputFileError(path, f"not a loadable checkpoint ({exc.__class__.__name__})") from None


def expected_sha256(path: Path) -> str | None:
    sums = path.parent / "SHA256SUMS"
    if not sums.is_file():
        return None
    for line in sums.read_text().splitlines():
        parts = line.split()
        if len(parts) == 2 and parts[1].lstrip("*") == path.name:
            return parts[0]
    return None


def load_checked(path: str | Path) -> dict:
    """Load shipped weights after verifying them against ``SHA256SUMS`` in the same folder."""
    path = Path(path)
    if not path.is_file():
        raise InputFileError(path, "weights file not found")
    want = expected_sha256(path)
    if want is None:
        raise InputFileError(path, f"no checksum for {path.name} in {path.parent / 'SHA256SUMS'}")
    got = sha256_of(path)
    if got != want:
        raise InputFileError(path, f"checksum mismatch (SHA256SUMS says {want[:12]}…, file is {got[:12]}…); "
                                   "the file is corrupt or was replaced")
    return load_checkpoint(path)


def load_weights(path: str | Path) -> dict:
    """Shipped weights (a folder with ``SHA256SUMS``: verified) or a run's checkpoint."""
    path = Path(path)
    return load_checked(path) if (path.parent / "SHA256SUMS").exists() else load_checkpoint(path)


def ship_checkpoint(src: str | Path, dst: str | Path, resumable: bool = False) -> None:
    """Copy a run checkpoint into ``weights/`` compactly: float tensors stored as float16 (loading
    casts them back into the float32 model and optimizer), the optimizer and scheduler kept only
    when ``resumable``. Rewrite ``SHA256SUMS`` afterwards (:func:`write_sha256sums`)."""
    import torch

    def half(x):
        if isinstance(x, torch.Tensor):
            return x.half() if x.is_floating_point() else x
        if isinstance(x, dict):  # Adam's step counts stay exact
            return {k: v if k == "step" else half(v) for k, v in x.items()}
        if isinstance(x, list | tuple):
            return type(x)(half(v) for v in x)
        return x

    ck = load_checkpoint(src)
    keep = {"model", "config", "history", "kind", "epoch"} | ({"optimizer", "scheduler"} if resumable else set())
    save_checkpoint(dst, {k: (half(v) if k in ("model", "optimizer") else v) for k, v in ck.items() if k in keep})


def config_from_dict(cls, d: dict):
    """A frozen config dataclass from its saved JSON dict (lists back to tuples, unknown keys dropped)."""
    names = {f.name for f in fields(cls)}
    return cls(**{k: tuplify(v) for k, v in d.items() if k in names})


def write_sha256sums(folder: str | Path) -> None:
    """Rewrite ``SHA256SUMS`` for every ``*.pt`` in ``folder``."""
    folder = Path(folder)
    lines = [f"{sha256_of(p)}  {p.name}" for p in sorted(folder.glob("*.pt"))]
    atomic_write_bytes(folder / "SHA256SUMS", ("\n".join(lines) + "\n").encode())


def tuplify(x):
    """JSON lists back into the nested tuples of a frozen config."""
    return tuple(tuplify(v) for v in x) if isinstance(x, list) else x
