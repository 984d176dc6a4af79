"""How a console script runs its subcommand: one home for the error convention.

Each ``sng-*`` program builds an ``argparse`` parser whose subcommands set ``fn`` (a function of
the parsed namespace returning the exit status) and calls ``run(parser, argv)``. A ``ValueError``
(bad user input, which the library reports naming the field and value) becomes one line
``PROG: error: MESSAGE`` on stderr and exit status 2, as argparse reports a bad option;
anything else is a bug and keeps its traceback.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence


def run(parser: argparse.ArgumentParser, argv: Sequence[str] | None = None) -> int:
    """Parse ``argv`` (None: sys.argv[1:]) and run the chosen subcommand's ``fn``; returns its
    exit status, or 2 after printing a ``ValueError`` as ``PROG: error: MESSAGE``."""
    args = parser.parse_args(argv)
    try:
        return int(args.fn(args))
    except ValueError as err:
        print(f"{parser.prog}: error: {err}", file=sys.stderr)
        return 2
