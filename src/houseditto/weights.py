"""Checkpoints for everyone: the packaged weights, sha256 checks, and loading by ``kind``.

The bottom layer of model loading: it imports only :mod:`houseditto.errors`,
:mod:`houseditto.io_utils` and the standard library (torch inside the functions that need it), so
the pipeline, the data collectors, the evaluation and the CLI load models without touching training
code.

A checkpoint is a ``torch.save`` dict: ``model`` (state dict), ``config`` (JSON-able training +
model config; ``config["net"]`` builds the network), ``kind`` (``"affordance"``, ``"articulation"``
or ``"verifier"``), ``history`` and ``epoch``; a resumable one (a run's ``last.pt``, a shipped
``*_last.pt``) also holds ``optimizer`` and ``scheduler``. Shipped weights live inside the package
(:data:`PACKAGED_WEIGHTS`, also reachable as ``weights/`` at the repository root) beside a
``SHA256SUMS`` file; :func:`load_model` verifies a file against the ``SHA256SUMS`` beside it
whenever there is one, and never unpickles code (``weights_only=True``).
"""

from __future__ import annotations

import hashlib
import io
from dataclasses import dataclass
from pathlib import Path

from houseditto.errors import InputFileError
from houseditto.io_utils import atomic_write_bytes

PACKAGED_WEIGHTS = Path(__file__).resolve().parent / "checkpoints"
"""The folder of the shipped checkpoints inside the installed package (``houseditto/checkpoints``)."""

SUMS_NAME = "SHA256SUMS"
KINDS = ("affordance", "articulation", "verifier")
_CHUNK = 1 << 20


def packaged(name: str) -> str:
    """The path (as a string, for config defaults) of the shipped checkpoint ``name``, e.g. ``"affordance.pt"``."""
    return str(PACKAGED_WEIGHTS / name)


def sha256_of(path: str | Path) -> str:
    """Hex sha256 of a file's bytes."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(_CHUNK), b""):
            h.update(chunk)
    return h.hexdigest()


def expected_sha256(path: str | Path) -> str | None:
    """The checksum ``SHA256SUMS`` beside ``path`` lists for it (``None``: no such file or line)."""
    path = Path(path)
    sums = path.parent / SUMS_NAME
    if not sums.is_file():
        return None
    for line in sums.read_text().splitlines():
        parts = line.split()
        if len(parts) == 2 and parts[1].lstrip("*") == path.name:
            return parts[0]
    return None


def write_sha256sums(folder: str | Path) -> None:
    """Rewrite ``SHA256SUMS`` for every ``*.pt`` in ``folder``."""
    folder = Path(folder)
    lines = [f"{sha256_of(p)}  {p.name}" for p in sorted(folder.glob("*.pt"))]
    atomic_write_bytes(folder / SUMS_NAME, ("\n".join(lines) + "\n").encode())


def verify_checksum(path: str | Path) -> None:
    """Refuse ``path`` when a ``SHA256SUMS`` sits beside it and does not list it or lists another sum."""
    path = Path(path)
    if not (path.parent / SUMS_NAME).is_file():
        return
    want = expected_sha256(path)
    if want is None:
        raise InputFileError(path, f"no checksum for {path.name} in {path.parent / SUMS_NAME}")
    got = sha256_of(path)
    if got != want:
        raise InputFileError(path, f"checksum mismatch ({SUMS_NAME} says {want[:12]}…, file is {got[:12]}…); "
                                   "the file is corrupt or was replaced")


def save_checkpoint(path: str | Path, state: dict) -> None:
    """``torch.save`` of ``state`` written atomically."""
    import torch

    buf = io.BytesIO()
    torch.save(state, buf)
    atomic_write_bytes(path, buf.getvalue())


def load_checkpoint(path: str | Path) -> dict:
    """The raw checkpoint dict, loaded with ``weights_only=True`` (no code runs from the file); no checksum."""
    import torch

    path = Path(path)
    if not path.is_file():
        raise InputFileError(path, "no such checkpoint")
    try:
        ck = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:
        raise InputFileError(path, f"not a loadable checkpoint ({exc.__class__.__name__})") from None
    if not isinstance(ck, dict) or "model" not in ck:
        raise InputFileError(path, "not a houseditto checkpoint (no 'model' entry)")
    return ck


def load_checked(path: str | Path) -> dict:
    """Shipped weights: the checkpoint dict after verifying it against ``SHA256SUMS`` (which must exist)."""
    path = Path(path)
    if not path.is_file():
        raise InputFileError(path, "weights file not found")
    if not (path.parent / SUMS_NAME).is_file():
        raise InputFileError(path, f"no checksum for {path.name} in {path.parent / SUMS_NAME}")
    verify_checksum(path)
    return load_checkpoint(path)


@dataclass(frozen=True)
class LoadedModel:
    """A checkpoint read for inference."""

    state: dict
    """The network's state dict (float16 tensors of shipped files are cast back by ``load_state_dict``)."""
    config: dict
    """The stored training config; ``config["net"]`` is the network's architecture."""
    kind: str
    """What the file holds: one of :data:`KINDS`."""
    path: str
    """Where it was read from."""


def load_model(path: str | Path, kind: str) -> LoadedModel:
    """Read the ``kind`` checkpoint at ``path`` for inference.

    Verifies the checksum when a ``SHA256SUMS`` sits beside the file (without one, e.g. a user's own
    training run, the file is loaded with a logged warning that it was not verified), then refuses a
    file that holds another kind of model (one line naming the file, the expected and the found kind).
    A file without a stored ``kind`` (written before kinds were stored) is accepted for any kind.
    """
    path = Path(path)
    if not path.is_file():
        raise InputFileError(path, f"{kind} weights file not found")
    if not (path.parent / SUMS_NAME).is_file():
        import logging

        logging.getLogger("houseditto").warning("%s: no %s beside it; loaded without a checksum check", path,
                                                SUMS_NAME)
    verify_checksum(path)
    ck = load_checkpoint(path)
    found = ck.get("kind")
    if found is not None and found != kind:
        raise InputFileError(path, f"holds a model of kind {found!r}, expected {kind!r}")
    config = ck.get("config") or {}
    if not isinstance(config, dict):
        raise InputFileError(path, "stored config is not a dict")
    return LoadedModel(ck["model"], config, found or kind, str(path))


def build_model(path: str | Path, kind: str, net_cls, net_config_cls, inputs_cls):
    """A network in eval mode from a ``kind`` checkpoint (:func:`load_model`): ``net_cls(net config,
    inputs)`` with the architecture (``net_config_cls``) and the inputs it was trained on
    (``inputs_cls.from_config``) read from the stored config, then its weights."""
    ck = load_model(path, kind)
    model = net_cls(config_from_dict(net_config_cls, ck.config.get("net", {})), inputs_cls.from_config(ck.config))
    model.load_state_dict(ck.state)
    return model.eval()


def config_from_dict(cls, d: dict):
    """A frozen config dataclass from its saved JSON dict (lists back to tuples, unknown keys dropped)."""
    from dataclasses import fields

    names = {f.name for f in fields(cls)}
    return cls(**{k: tuplify(v) for k, v in (d or {}).items() if k in names})


def tuplify(x):
    """JSON lists back into the nested tuples of a frozen config."""
    return tuple(tuplify(v) for v in x) if isinstance(x, list) else x
