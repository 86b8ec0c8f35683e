"""Library messages in the command's words: Python arguments become option names."""

from __future__ import annotations

import re

#: Python arguments that library messages name, and the options that set them.
FLAGS = {"k": "--k", "eps": "--eps", "m": "--m", "select": "--select", "mass": "--mass", "operator": "--operator",
         "refine_k": "--refine-k", "clusters": "--clusters", "smoothing": "--smoothing", "repair": "--repair",
         "components": "--components", "force": "--force", "sources": "--sources", "source": "--source",
         "jobs": "--jobs", "dask_workers": "--dask-workers", "threads": "--threads"}


def for_cli(message: str, arguments: tuple[str, ...] = ()) -> str:
    """``message`` with ``name=value`` written as ``--flag value``, and each of ``arguments`` as its flag.

    Examples
    --------
    >>> for_cli("k = 5000 must be below 1980; pass a smaller k", ("k",))
    '--k 5000 must be below 1980; pass a smaller --k'
    >>> for_cli("pass repair=True to gisif.prepare to fix it")
    'pass --repair to fix it'
    >>> for_cli("pass components='largest' or components='all' to gisif.prepare")
    'pass --components largest or --components all'
    """
    message = re.sub(r" (?:to|in) gisif\.\w+", "", message)
    for name, flag in FLAGS.items():
        message = re.sub(rf"\b{name}=True\b", flag, message)
        message = re.sub(rf"\b{name}='?([\w.]+)'?", rf"{flag} \1", message)
        if name in arguments:
            message = re.sub(rf"(?<![\w.'-]){name} = ", f"{flag} ", message)
            message = re.sub(rf"(?<![\w.'-]){name}(?![\w'-])", flag, message)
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
