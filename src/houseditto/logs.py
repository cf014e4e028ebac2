"""The ``houseditto`` logger: what a run reports as it goes (stages, skipped scenes, epoch metrics).

Library code logs to ``logging.getLogger("houseditto")`` and never prints; an application decides
where it goes. The CLI calls :func:`configure` (INFO, or WARNING with ``--quiet``), which writes
through ``tqdm.write`` to stderr so that messages do not tear the progress bars. A Python user
gets standard logging: ``logging.basicConfig(level=logging.INFO)`` shows the same messages.
"""

from __future__ import annotations

import logging
import sys

LOGGER_NAME = "houseditto"
log = logging.getLogger(LOGGER_NAME)


class _TqdmHandler(logging.Handler):
    def emit(self, record: logging.LogRecord) -> None:
        from tqdm import tqdm

        try:
            tqdm.write(self.format(record), file=sys.stderr)
        except Exception:  # a handler never raises into the caller
            self.handleError(record)


def configure(quiet: bool = False) -> None:
    """Send the ``houseditto`` logger's records to stderr as ``[houseditto] message`` lines (once)."""
    log.setLevel(logging.WARNING if quiet else logging.INFO)
    if not any(isinstance(h, _TqdmHandler) for h in log.handlers):
        handler = _TqdmHandler()
        handler.setFormatter(logging.Formatter("[houseditto] %(message)s"))
        log.addHandler(handler)
