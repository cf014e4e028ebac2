"""``houseditto <verb>``: one command line, verbs as thin functions over library calls.

The parser (:mod:`houseditto.cli.parser`) is built without importing numpy, torch or pybullet, so
``houseditto --help`` is fast. User mistakes print ``error: <file>: <problem>`` and exit with
status 2, never a traceback.
"""

from __future__ import annotations

import sys


def build_parser(only: str | None = None):
    """The ``houseditto`` parser (``only``: see :func:`houseditto.cli.parser.build_parser`)."""
    from houseditto.cli.parser import build_parser as build

    return build(only)


def main(argv: list[str] | None = None) -> int:
    from houseditto.cli.parser import VERBS
    from houseditto.errors import HousedittoError

    argv = list(sys.argv[1:] if argv is None else argv)
    verb = next((a for a in argv if a in VERBS), "")
    args = build_parser(verb).parse_args(argv)
    args.argv = argv
    from houseditto.logs import configure

    configure(quiet=getattr(args, "quiet", False))
    from houseditto.threads import limit_threads

    limit_threads(1)  # training sets its own torch threads (--threads)
    try:
        return int(args.func(args) or 0)
    except HousedittoError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
