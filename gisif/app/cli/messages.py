"""Library messages in the command's words: Python arguments become option names."""

from __future__ import annotations

import re

#: Python arguments that library messages name, and the options that set them.
FLAGS = {"k": "--k", "eps": "--eps", "m": "--m", "select": "--select", "mass": "--mass", "operator": "--operator",
         "refine_k": "--refine-k", "clusters": "--clusters", "smoothing": "--smoothing", "repair": "--repair",
         "components": "--components", "force": "--force", "sources": "--sources", "source": "--source",
         "jobs": "--jobs", "dask_workers": "--dask-workers", "threads": "--threads", "scheduler": "--scheduler"}
#: Where a Python name in a message starts: not inside a word, a path, a file name or a quoted value.
_START = r"(?<![\w./'\-])"


def for_cli(message: str, arguments: tuple[str, ...] | None = None, protect: tuple[str, ...] = ()) -> str:
    r"""``message`` in the command's words: each of ``arguments`` as its option (``FLAGS``), ``name=value`` as
    ``--flag value``; the strings in ``protect`` (the command's paths and names) are left exactly as they are,
    with control characters escaped, so a message stays one line about the same files.

    ``arguments`` are the names the message speaks of (``GisifError.arguments``); for a warning or note,
    which carries none, the names written as ``name=...``.

    Examples
    --------
    >>> for_cli("k = 5000 must be below 1980; pass a smaller k", ("k",))
    '--k 5000 must be below 1980; pass a smaller --k'
    >>> for_cli("pass repair=True to gisif.prepare to fix it")
    'pass --repair to fix it'
    >>> for_cli("pass components='largest' or components='all' to gisif.prepare")
    'pass --components largest or --components all'
    >>> for_cli("o/k=5.npz exists; pass force=True to overwrite", ("force",), protect=("k=5",))
    'o/k=5.npz exists; pass --force to overwrite'
    >>> for_cli("a\nb.off: no such file", protect=("a\nb.off",))
    "'a\\nb.off': no such file"
    """
    kept = sorted({p for p in protect if p and p in message}, key=len, reverse=True)
    for i, text in enumerate(kept):
        message = message.replace(text, f"\x00{i}\x00")
    message = re.sub(r" (?:to|in) gisif\.\w+", "", message)
    if arguments is None:
        arguments = tuple(name for name in FLAGS if re.search(rf"{_START}{name}=", message))
    for name in arguments:
        flag = FLAGS.get(name)
        if flag is None:
            continue
        message = re.sub(rf"{_START}{name}=True\b", flag, message)
        message = re.sub(rf"{_START}{name}='?([\w.]+)'?", rf"{flag} \1", message)
        message = re.sub(rf"{_START}{name} = ", f"{flag} ", message)
        message = re.sub(rf"{_START}{name}(?![\w'-])", flag, message)
    for i, text in enumerate(kept):
        message = message.replace(f"\x00{i}\x00", text if text.isprintable() else repr(text))
    return message


def os_error_message(exc: OSError) -> str:
    """One line for a file-system error: the path, what went wrong, and what to do.

    Examples
    --------
    >>> os_error_message(NotADirectoryError(20, "Not a directory", "x/a.npz"))
    'x/a.npz: not a directory; pass a folder that is not an existing file'
    """
    where = f"{exc.filename}: " if exc.filename else ""
    what = (exc.strerror or str(exc) or type(exc).__name__).lower()
    advice = {PermissionError: "choose a writable output folder (--out) or fix its permissions",
              NotADirectoryError: "pass a folder that is not an existing file",
              FileExistsError: "pass a folder that is not an existing file"}
    hint = next((text for kind, text in advice.items() if isinstance(exc, kind)), "")
    if getattr(exc, "errno", None) == 28:
        hint = "free disk space or choose another output folder (--out)"
    return f"{where}{what}{'; ' + hint if hint else ''}"


def one_line(message: str) -> str:
    """A message of several lines (one per finding of a shape) as the one line the command prints: the shape's
    name said once, and an advice that every finding ends with said once, at the end.

    Examples
    --------
    >>> one_line("s: 1 edge (first: 3); pass --repair to fix it\\ns: 2 faces (first: 4); pass --repair to fix it")
    's: 1 edge (first: 3); 2 faces (first: 4); pass --repair to fix it'
    >>> one_line("a problem")
    'a problem'
    """
    lines = [line.strip() for line in message.splitlines() if line.strip()]
    if len(lines) <= 1:
        return message.strip()
    name = lines[0].split(": ", 1)[0] + ": "
    if all(line.startswith(name) for line in lines):
        lines = [lines[0], *(line.removeprefix(name) for line in lines[1:])]
    advice = {line.rsplit("; ", 1)[-1] if "; " in line else None for line in lines}
    shared = advice.pop() if len(advice) == 1 else None
    if shared:
        lines = [line.removesuffix(f"; {shared}") for line in lines]
    return "; ".join(lines) + (f"; {shared}" if shared else "")
