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
import importlib
import os
import signal
import sys
import warnings

from ...errors import GisifError, GisifWarning, Interrupted
from ...version import __version__
from .messages import for_cli, one_line, os_error_message

#: The command groups (``gisif.app.cli.MODULE``) in the order ``gisif --help`` lists their commands. Each registers
#: its commands, the help line of each the first line of its ``run_NAME`` docstring. None imports anything numerical
#: (a command loads numpy, scipy and libigl once its options are checked and its outputs claimed), so the parser is
#: built whole and ``--help``, ``--version`` and a refused option start at once (docs/experiments/startup.md).
COMMAND_GROUPS = ("analyze", "batch", "symmetry", "pictures", "shapes", "cache")
#: Exit status when the reader of stdout went away (128 + SIGPIPE).
BROKEN_PIPE = 141


class Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one ``gisif: error:`` line (no usage block), exit status 2."""

    def error(self, message: str):
        print(f"gisif: error: {self.prog}: {message} (see '{self.prog} --help')", file=sys.stderr)
        sys.exit(2)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``gisif`` command, every command with its options (``COMMAND_GROUPS``)."""
    parser = Parser(prog="gisif", description="Spectral Global Intrinsic Symmetry Invariant "
                    "Functions (GISIFs) of 3D shapes.")
    parser.add_argument("--version", action="version", version=f"gisif {__version__}")
    parser.add_argument("--debug", action="store_true", help="show tracebacks for errors")
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for module in COMMAND_GROUPS:
        importlib.import_module(f".{module}", __name__).register(commands)
    return parser


def _interrupting(received: list[int]):
    """A signal handler that notes the signal in ``received`` and raises ``Interrupted``: an exception a signal
    caused elsewhere than in Python code (e.g. a native module's initialization turns it into ``ImportError``) is
    then reported as that stop."""
    def handler(signum, frame):
        received.append(signum)
        raise Interrupted(signum)

    return handler


def _show_warning(message, category, filename, lineno, file=None, line=None):
    """gisif's warnings as one ``warning:`` line in the command's words; others as Python prints them."""
    if issubclass(category, GisifWarning):
        print(f"warning: {for_cli(message)}", file=sys.stderr)
    else:
        _PYTHON_SHOWWARNING(message, category, filename, lineno, file, line)


_PYTHON_SHOWWARNING = warnings.showwarning


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit status (2 for bad input, 128 + signal when stopped)."""
    received: list[int] = []  # the stop signals this run received
    previous = {signum: signal.signal(signum, _interrupting(received)) for signum in _stop_signals()}
    warnings.showwarning = _show_warning
    try:
        argv = json_file_option(sys.argv[1:] if argv is None else list(argv))
        args = build_parser().parse_args(argv)
        return _run(args)
    except KeyboardInterrupt as exc:
        return _stopped(getattr(exc, "signum", signal.SIGINT), getattr(exc, "message", ""))
    except BrokenPipeError:  # the reader of stdout went away (``| head``): stop quietly
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return BROKEN_PIPE
    except Exception:
        if received:  # raised where the signal struck (inside a native import), not a fault of its own
            return _stopped(received[0], "")
        raise
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)
        warnings.showwarning = _PYTHON_SHOWWARNING


def _stop_signals() -> list[int]:
    """SIGTERM, and SIGINT where Python's own handler is in place (not where the caller ignores Ctrl-C)."""
    return [signal.SIGTERM] + ([signal.SIGINT] if signal.getsignal(signal.SIGINT) is signal.default_int_handler
                               else [])


def _stopped(signum: int, detail: str) -> int:
    print(f"gisif: stopped by {signal.Signals(signum).name}{'; ' + detail if detail else ''}", file=sys.stderr)
    return 128 + signum


def json_file_option(argv: list[str]) -> list[str]:
    """``argv`` with ``--json=FILE`` written as ``--json-out FILE`` (``--json`` itself is a flag: JSON on stdout).

    Examples
    --------
    >>> json_file_option(["analyze", "--json=s.json", "s.off", "--json"])
    ['analyze', '--json-out', 's.json', 's.off', '--json']
    """
    out = []
    for item in argv:
        if item.startswith("--json="):
            out += ["--json-out", item.removeprefix("--json=")]
        else:
            out.append(item)
    return out


def _run(args) -> int:
    from .outputs import claim_summary

    try:
        with _thread_budget(args), contextlib.ExitStack() as held:
            args.held = held  # the command's claims on its outputs, released when it ends
            claim_summary(args)
            status = args.run(args) or 0
        _flush_stdout()
        return status
    except BrokenPipeError:
        raise
    except (GisifError, OSError, MemoryError) as exc:
        if args.debug:
            raise
        from .outputs import protected_names

        print(f"gisif: error: {one_line(user_message(exc, protected_names(args)))}", file=sys.stderr)
        return 2


def _flush_stdout() -> None:
    """Flush what the command printed (``write_stdout``)."""
    from .outputs import write_stdout

    write_stdout("", end="")


@contextlib.contextmanager
def _thread_budget(args):
    """The command's cores: ``args.cores`` (``--threads``, capped at the machine's, else the ones idle when it
    starts) and ``args.asked`` (``--threads`` or None); each stage takes ``gisif.threads.stage_threads`` of them
    (``runner.stage_cores``), the rest of the command runs with that of ``"other"`` BLAS threads, the libraries that
    load later included (``gisif.threads.process_threads``)."""
    from ... import system, threads

    asked, cores = getattr(args, "threads", None), system.machine_cores()
    if asked is not None and asked > cores and args.command != "batch":
        print(f"note: --threads {asked} is more than the {cores} cores this process may use; using {cores}",
              file=sys.stderr)
    args.asked = min(asked, cores) if asked else None
    args.cores = args.asked or system.idle_cores()
    with threads.process_threads(threads.stage_threads("other", args.cores, args.asked)):
        yield


class StdoutError(OSError):
    """Standard output could not be written (a full disk, ``/dev/full``); the command's files are not affected."""


def user_message(exc: BaseException, protect: tuple[str, ...] = ()) -> str:
    """What the user is told about a library, file-system or memory error, in the command's words
    (``protect``: the command's paths and names, kept as they are; ``messages.for_cli``).

    Examples
    --------
    >>> user_message(PermissionError(13, "Permission denied", "out/a.npz"))
    'out/a.npz: permission denied; choose a writable output folder (--out) or fix its permissions'
    >>> user_message(StdoutError(28, "No space left on device"))
    'could not write to standard output (no space left on device); every output file written is complete'
    """
    if isinstance(exc, GisifError):
        return for_cli(exc, protect)
    if isinstance(exc, MemoryError):
        return "out of memory; pass a smaller --k or decimate the shape"
    if isinstance(exc, StdoutError):
        return (f"could not write to standard output ({(exc.strerror or '').lower()}); every output file written is "
                "complete")
    return for_cli(os_error_message(exc), protect)


if __name__ == "__main__":
    sys.exit(main())
