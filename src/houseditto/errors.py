"""User-facing errors: one line that names the file (or value) and the problem."""

from __future__ import annotations


class HousedittoError(Exception):
    """A user mistake or bad input; the CLI prints ``error: <message>`` and exits with status 2."""


class InputFileError(HousedittoError):
    """A file given by the user cannot be used; the message names the file."""

    def __init__(self, path, problem: str):
        super().__init__(f"{path}: {problem}")
        self.path = str(path)
        self.problem = problem
