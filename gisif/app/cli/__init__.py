"""The ``gisif`` command: one module per command group, each registering its sub-commands.

``analyze`` (analyze, groups, repair, demo), ``symmetry`` (orbits, segment, mirror,
evaluate), ``pictures`` (render, view), ``shapes`` (perturb, synth), ``batch`` and ``cache``.
Library errors name Python arguments; ``messages.for_cli`` says them as options.

Exit status: 0 success, 1 some shapes of a batch failed, 2 an error (one ``gisif: error:``
line, argument errors included), 130 / 143 stopped by SIGINT / SIGTERM, 141 output pipe closed.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import signal
import sys
import warnings

from ...errors import GisifError, GisifWarning, Interrupted
from ...version import __version__
from . import analyze, batch, cache, pictures, shapes, symmetry
from .messages import for_cli, os_error_message

#: Command groups in the order ``gisif --help`` lists them.
GROUPS = (analyze, batch, symmetry, pictures, shapes, cache)
#: Exit status when the reader of stdout went away (128 + SIGPIPE).
BROKEN_PIPE = 141


class Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one ``gisif: error:`` line (no usage block), exit status 2."""

    def error(self, message: str):
        print(f"gisif: error: {self.prog}: {message} (see '{self.prog} --help')", file=sys.stderr)
        sys.exit(2)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``gisif`` command."""
    parser = Parser(prog="gisif", description="Spectral Global Intrinsic Symmetry Invariant "
                    "Functions (GISIFs) of 3D shapes.")
    parser.add_argument("--version", action="version", version=f"gisif {__version__}")
    parser.add_argument("--debug", action="store_true", help="show tracebacks for errors")
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for group in GROUPS:
        group.register(commands)
    return parser


def _raise_interrupted(signum, frame):
    raise Interrupted(signum)


def _show_warning(message, category, filename, lineno, file=None, line=None):
    """gisif's warnings as one ``warning:`` line in the command's words; others as Python prints them."""
    if issubclass(category, GisifWarning):
        print(f"warning: {for_cli(str(message))}", file=sys.stderr)
    else:
        _PYTHON_SHOWWARNING(message, category, filename, lineno, file, line)


_PYTHON_SHOWWARNING = warnings.showwarning


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit status (2 for bad input, 128 + signal when stopped)."""
    previous = signal.signal(signal.SIGTERM, _raise_interrupted)
    warnings.showwarning = _show_warning
    try:
        args = build_parser().parse_args(argv)
        status = _run(args)
        sys.stdout.flush()
        return status
    except KeyboardInterrupt as exc:
        signum = getattr(exc, "signum", signal.SIGINT)
        detail = getattr(exc, "message", "")
        print(f"gisif: stopped by {signal.Signals(signum).name}{'; ' + detail if detail else ''}", file=sys.stderr)
        return 128 + signum
    except BrokenPipeError:  # the reader of stdout went away (``| head``): stop quietly
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return BROKEN_PIPE
    finally:
        signal.signal(signal.SIGTERM, previous)
        warnings.showwarning = _PYTHON_SHOWWARNING


def _run(args) -> int:
    from .options import claim_summary

    try:
        with _thread_budget(args), contextlib.ExitStack() as held:
            args.held = held  # the command's claims on its outputs, released when it ends
            claim_summary(args)
            return args.run(args) or 0
    except BrokenPipeError:
        raise
    except (GisifError, OSError, MemoryError) as exc:
        if args.debug:
            raise
        for line in user_message(exc).splitlines() or [""]:
            print(f"gisif: error: {line}", file=sys.stderr)
        return 2


@contextlib.contextmanager
def _thread_budget(args):
    """The command's cores (``--threads``, else the idle ones when it starts, kept for the whole command) as BLAS
    threads and for the k-d tree queries."""
    from ... import system, threads

    threads.set_budget(getattr(args, "threads", None) or system.idle_cores())
    try:
        with threads.blas_threads(threads.budget()):
            yield
    finally:
        threads.set_budget(None)


def user_message(exc: BaseException) -> str:
    """What the user is told about a library, file-system or memory error, in the command's words.

    Examples
    --------
    >>> user_message(PermissionError(13, "Permission denied", "out/a.npz"))
    'out/a.npz: permission denied; choose a writable output folder (--out) or fix its permissions'
    """
    if isinstance(exc, GisifError):
        return for_cli(str(exc), exc.arguments)
    if isinstance(exc, MemoryError):
        return "out of memory; pass a smaller --k or decimate the shape"
    return os_error_message(exc)


if __name__ == "__main__":
    sys.exit(main())
