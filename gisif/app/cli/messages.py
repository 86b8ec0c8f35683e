"""Library messages in the command's words: the arguments a message names (``gisif.errors.named``) said as the
options that set them (``FLAGS``), on one line."""

from __future__ import annotations

from ...errors import Text

#: Python arguments that library messages name, and the options that set them.
FLAGS = {"k": "--k", "eps": "--eps", "m": "--m", "select": "--select", "mass": "--mass", "operator": "--operator",
         "refine_k": "--refine-k", "clusters": "--clusters", "smoothing": "--smoothing", "repair": "--repair",
         "components": "--components", "force": "--force", "sources": "--sources", "source": "--source",
         "jobs": "--jobs", "dask_workers": "--dask-workers", "threads": "--threads", "scheduler": "--scheduler",
         "max_order": "--max-order", "seed": "--seed"}


def for_cli(message, protect: tuple[str, ...] = ()) -> str:
    r"""``message`` (a ``Text``, an error or warning that carries one, or a plain string) in the command's words:
    each argument it names as its option (``FLAGS``); the strings in ``protect`` (the command's paths and names)
    with control characters escaped, so a message stays one line.

    Examples
    --------
    >>> from gisif.errors import ParameterError, named, python_only
    >>> for_cli(ParameterError(f"{named('k')} = 5000 must be below 1980; pass a smaller {named('k')}"))
    '--k 5000 must be below 1980; pass a smaller --k'
    >>> for_cli(Text(f"pass {named('repair', True)}{python_only(' to gisif.prepare')} to fix it"))
    'pass --repair to fix it'
    >>> for_cli(Text(f"pass {named('components', 'largest')} or {named('components', 'all')}"))
    'pass --components largest or --components all'
    >>> for_cli("a\nb.off: no such file", protect=("a\nb.off",))
    "'a\\nb.off': no such file"
    """
    rendered = Text(message).render(FLAGS.get)
    for path in sorted({p for p in protect if p and not p.isprintable()}, key=len, reverse=True):
        rendered = rendered.replace(path, repr(path))
    return rendered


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
