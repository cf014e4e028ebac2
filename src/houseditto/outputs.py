"""Where a command writes: checked before any compute, filled only when the whole command succeeded.

:func:`check_output_dir` / :func:`check_output_file` refuse, in one line naming the path, an output
that cannot be written (an existing file where a folder is wanted or the reverse, an ancestor that is
a file, a folder without write permission) — before minutes of compute are spent.
:func:`staged_dir` gives a command a fresh sibling folder to write into and moves its contents into
the real output folder only when the block ends without an exception; on failure the stage is
deleted and whatever the output folder held before is untouched; a stage left by a killed command is
removed when the next command writes into the same folder.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from houseditto.errors import InputFileError
from houseditto.io_utils import checked_path
from houseditto.logs import log


def _writable_ancestor(path: Path) -> None:
    """The nearest existing ancestor of ``path`` must be a folder we may write into."""
    for parent in path.parents:
        if parent.exists():
            if not parent.is_dir():
                raise InputFileError(path, f"cannot be created: {parent} is a file, not a folder")
            if not os.access(parent, os.W_OK | os.X_OK):
                raise InputFileError(path, f"cannot be created: no permission to write in {parent}")
            return


def check_output_dir(path) -> Path:
    """``path`` as an output folder: absent (and creatable) or an existing writable folder."""
    path = checked_path(path)
    if path.exists():
        if not path.is_dir():
            raise InputFileError(path, "is an existing file; the output must be a folder")
        if not os.access(path, os.W_OK | os.X_OK):
            raise InputFileError(path, "output folder is not writable")
        return path
    _writable_ancestor(path)
    return path


def check_output_file(path) -> Path:
    """``path`` as an output file: not a folder, in a folder that exists or can be created."""
    path = checked_path(path)
    if path.is_dir():
        raise InputFileError(path, "is a folder; the output must be a file")
    if path.exists() and not os.access(path, os.W_OK):
        raise InputFileError(path, "output file is not writable")
    _writable_ancestor(path)
    return path


@contextmanager
def staged_dir(out) -> Iterator[Path]:
    """A fresh folder beside ``out`` to write into; its contents replace those of the same names in
    ``out`` when the block succeeds (other files in ``out`` are kept), and it is removed either way."""
    out = check_output_dir(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    for stale in out.parent.glob(f".{out.name}.partial-*"):  # left by a killed run into the same folder
        log.info("removing %s, left by an interrupted run", stale)
        shutil.rmtree(stale, ignore_errors=True)
    stage = Path(tempfile.mkdtemp(prefix=f".{out.name}.partial-", dir=out.parent))
    try:
        yield stage
        out.mkdir(parents=True, exist_ok=True)
        for item in sorted(stage.iterdir()):
            target = out / item.name
            if target.is_dir() and not target.is_symlink():
                shutil.rmtree(target)
            elif target.exists() or target.is_symlink():
                target.unlink()
            os.replace(item, target)
    finally:
        shutil.rmtree(stage, ignore_errors=True)
