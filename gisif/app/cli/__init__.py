"""The ``gisif`` command: one module per command group, each registering its sub-commands.

``analyze`` (analyze, groups, repair, demo), ``symmetry`` (orbits, segment, mirror,
evaluate), ``pictures`` (render, view), ``shapes`` (perturb, synth) and ``batch``.
Library errors name Python arguments; ``messages.for_cli`` says them as options.
"""

from __future__ import annotations

import argparse
import sys

from ...errors import GisifError
from ...version import __version__
from . import analyze, batch, pictures, shapes, symmetry
from .messages import for_cli

#: Command groups in the order ``gisif --help`` lists them.
GROUPS = (analyze, batch, symmetry, pictures, shapes)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``gisif`` command."""
    parser = argparse.ArgumentParser(prog="gisif", description="Spectral Global Intrinsic Symmetry Invariant "
                                     "Functions (GISIFs) of 3D shapes.")
    parser.add_argument("--version", action="version", version=f"gisif {__version__}")
    parser.add_argument("--debug", action="store_true", help="show tracebacks for errors")
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for group in GROUPS:
        group.register(commands)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit status (2 for bad input)."""
    args = build_parser().parse_args(argv)
    try:
        status = args.run(args)
    except GisifError as exc:
        if args.debug:
            raise
        for line in for_cli(str(exc), exc.arguments).splitlines():
            print(f"gisif: error: {line}", file=sys.stderr)
        return 2
    return status or 0


if __name__ == "__main__":
    sys.exit(main())
