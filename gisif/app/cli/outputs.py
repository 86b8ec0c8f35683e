"""The commands' outputs: stdout (text or the JSON summary), the claims on output files, and the summary."""

from __future__ import annotations

import os
import sys
from pathlib import Path

from ...files import claim, to_json, write_json


def write_stdout(text: str, end: str = "\n") -> None:
    """Print ``text`` and flush; a failure other than a closed pipe is a ``StdoutError``. Nothing is printed
    when the command was started with stdout closed (``>&-``)."""
    from . import StdoutError

    if sys.stdout is None:
        return
    try:
        print(text, end=end, flush=True)
    except BrokenPipeError:
        raise
    except OSError as exc:
        raise StdoutError(exc.errno, exc.strerror) from exc


def say(args, *lines: str) -> None:
    """Print ``lines`` on stdout unless ``--quiet`` or ``--json`` (JSON on stdout) asks for silence."""
    if not (args.quiet or args.json):
        for line in lines:
            write_stdout(line)


#: The options that name files a command reads (an output may never be one of them).
INPUT_OPTIONS = ("shape", "pairs", "symmetry", "results", "inputs", "map")


def input_files(args) -> list[Path]:
    """The files the command reads, from ``INPUT_OPTIONS``."""
    found = []
    for name in INPUT_OPTIONS:
        value = getattr(args, name, None)
        for item in value if isinstance(value, (list, tuple)) else [value]:
            if isinstance(item, (str, Path)) and Path(item).is_file():
                found.append(Path(item))
    return found


def protected_names(args) -> tuple[str, ...]:
    """The command's paths, file names and stems that a message could misread (``messages.for_cli``'s
    ``protect``): those holding ``=``, quotes, white space or control characters.

    Examples
    --------
    >>> import argparse
    >>> protected_names(argparse.Namespace(shape=Path("in/k=5.off"), out=Path("o"), k=3))
    ('in/k=5.off', 'k=5', 'k=5.off')
    """
    names = set()
    for value in vars(args).values():
        for item in value if isinstance(value, (list, tuple)) else [value]:
            if isinstance(item, Path):
                names.update({str(item), item.name, item.stem})
    return tuple(sorted(n for n in names if any(c in "='\"" or c.isspace() or not c.isprintable() for c in n)))


def shape_name(args) -> str:
    """The name of the shape the command reads, known before it is read (``read_shape`` names a shape, and
    ``read_and_analyze`` its largest component, by the file's stem): its output files are claimed first."""
    return args.shape.stem


def claim_outputs(args, paths, force: bool | None = None, role: str = "") -> list[Path]:
    """Claim the command's output files until it ends (``gisif.files.claim``): call it before the long work.

    Refuses, in one line, an output that exists (without ``--force``; ``force`` overrides it), that another run
    is writing, that is not a regular file or that is one of the command's inputs (``INPUT_OPTIONS``), and a file
    that the command already claimed for something else (``refuse_repeated``; ``role`` says what these are).
    """
    paths = [Path(p) for p in paths]
    if any("-" in path.parts for path in paths):
        from ...errors import ParameterError

        raise ParameterError(f"{next(p for p in paths if '-' in p.parts)}: '-' names no file here (gisif writes "
                             "files, not standard output); pass a path, and --json for the summary on stdout")
    refuse_repeated(args, paths, role or f"an output of '{args.command}'")
    force = getattr(args, "force", False) if force is None else force
    args.held.enter_context(claim(paths, force=force, inputs=input_files(args)))
    return paths


def refuse_repeated(args, paths, role: str) -> None:
    """Record ``paths`` as the command's outputs (``role``: what they are); ``ParameterError`` for one that names
    a file recorded already, under any spelling (``o/./a.npz``, a linked folder), so that no output of a run
    replaces another (``--json-out o/cone.npz`` beside ``analyze --out o``).

    Examples
    --------
    >>> import argparse
    >>> args = argparse.Namespace(command="analyze")
    >>> refuse_repeated(args, [Path("o/a.json")], "--json-out")
    >>> refuse_repeated(args, [Path("o/./a.npz"), Path("o/./a.json")], "an output of 'analyze'")
    Traceback (most recent call last):
    ...
    gisif.errors.ParameterError: o/a.json is named twice as an output of this run: as --json-out and as an \
output of 'analyze'; give each output its own path
    """
    from ...errors import ParameterError

    recorded = vars(args).setdefault("claimed", {})
    for path in paths:
        key = os.path.join(os.path.realpath(path.parent), path.name)
        if key in recorded:
            raise ParameterError(f"{path} is named twice as an output of this run: as {recorded[key][1]} and as "
                                 f"{role}; give each output its own path")
        recorded[key] = (path, role)


def claim_summary(args) -> None:
    """Claim the ``--json-out`` file of the command before it starts (``claim_outputs``)."""
    if args.json_out is not None:
        claim_outputs(args, [args.json_out], role="--json-out")


def finish(args, files, **keys) -> None:
    """The command's machine-readable summary, with the same first keys for every command: ``command``, ``shape``
    (the input path, or None), ``files`` (every file written, a flat list), then the command's own ``keys``.
    Printed on stdout with ``--json``, written to FILE with ``--json-out FILE``.
    """
    shape = getattr(args, "shape", None)
    summary = {"command": args.command, "shape": None if shape is None else str(shape),
               "files": [str(path) for path in files], **keys}
    if args.json and not args.quiet:
        write_stdout(to_json(summary), end="")
    if args.json_out is not None:
        write_json(args.json_out, summary)
        say(args, f"wrote {args.json_out}")
