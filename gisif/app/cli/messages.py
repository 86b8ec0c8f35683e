"""Library messages in the command's words: Python arguments become option names."""

from __future__ import annotations

import re

#: Python arguments that library messages name, and the options that set them.
FLAGS = {"k": "--k", "eps": "--eps", "m": "--m", "select": "--select", "mass": "--mass", "operator": "--operator",
         "refine_k": "--refine-k", "clusters": "--clusters", "smoothing": "--smoothing", "repair": "--repair",
         "components": "--components", "force": "--force", "sources": "--sources", "source": "--source"}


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
