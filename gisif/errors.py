"""One exception family for everything a user can get wrong.

Every error says what was found, where, and what to do. Bad arguments and files are also ``ValueError`` (and a
wrong type a ``TypeError``), so code written for numpy's errors catches gisif's. The CLI prints
the message on one line and exits with status 2; it never shows a traceback for these (``--debug`` does).

A message is a template that marks where it names a Python argument (``named``): ``str(error)`` says the
argument as Python does (``k``, ``repair=True``), and the command line renders the same template with its own
option names (``--k``, ``--repair``; ``Text.render``). Warnings and notes are ``Text`` too.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable

#: A mention of an argument in a template: MENTION, the name (with ``=value``), END.
MENTION, END = "\x1e", "\x1f"
#: The name of a mention that is text only a Python caller reads (``python_only``).
PYTHON_ONLY = ">"


def named(name: str, *value) -> str:
    """Where a message names the Python argument ``name``: alone (``k``; followed by `` = 5000``, the value it was
    given) or as a keyword with ``value`` (``repair=True``, ``operator='pbmh'``).

    Examples
    --------
    >>> str(Text(f"pass a smaller {named('k')}")), str(Text(f"pass {named('operator', 'pbmh')}"))
    ('pass a smaller k', "pass operator='pbmh'")
    >>> Text(f"{named('k')} = 5000 is too large").render({"k": "--k"}.get)
    '--k 5000 is too large'
    """
    return f"{MENTION}{name}{'=' + repr(value[0]) if value else ''}{END}"


def python_only(text: str) -> str:
    """Words of a message that only a Python caller needs (``" to gisif.prepare"``); the command line leaves them out.

    Examples
    --------
    >>> t = Text(f"pass {named('repair', True)}{python_only(' to gisif.prepare')}")
    >>> str(t), t.render({"repair": "--repair"}.get)
    ('pass repair=True to gisif.prepare', 'pass --repair')
    """
    return f"{MENTION}{PYTHON_ONLY}{text}{END}"


def mentions(template: str) -> list[tuple[str, str | None, str]]:
    """The pieces of ``template``: (name, value repr or None, the text after it); the text before the first
    mention comes as ("", None, text), text only Python says as (PYTHON_ONLY, text, after)."""
    first, *rest = template.split(MENTION)
    pieces = [("", None, first)]
    for piece in rest:
        inside, found, after = piece.partition(END)
        if not found:  # not a mention (a MENTION character in data): kept as text
            pieces.append(("", None, MENTION + piece))
        elif inside.startswith(PYTHON_ONLY):
            pieces.append((PYTHON_ONLY, inside[len(PYTHON_ONLY):], after))
        else:
            name, _, value = inside.partition("=")
            pieces.append((name, value or None, after))
    return pieces


def python_words(name: str, value: str | None, after: str) -> str:
    """A mention and the text after it as Python says them: ``name``, ``name=value``."""
    if name == PYTHON_ONLY:
        return (value or "") + after
    return (name if value is None else f"{name}={value}") + after


class Text(str):
    """A message: as a ``str`` it reads as Python (``python_words``); ``template`` keeps the marked arguments
    (``named``) so that ``render`` can say them another way (the command line's options).

    Examples
    --------
    >>> t = Text(f"{named('refine_k')} = 4 is too small; pass {named('repair', True)}")
    >>> str(t), t.arguments
    ('refine_k = 4 is too small; pass repair=True', ('refine_k', 'repair'))
    """

    template: str

    def __new__(cls, template: str = ""):
        template = template_of(template)
        text = super().__new__(cls, render(template, python_words))
        text.template = template
        return text

    @property
    def arguments(self) -> tuple[str, ...]:
        """The arguments the message names, in order, each once."""
        return tuple(dict.fromkeys(name for name, _, _ in mentions(self.template) if name and name != PYTHON_ONLY))

    def render(self, flag: Callable[[str], str | None]) -> str:
        """The message with each argument said by its option ``flag(name)``: ``--k 5000`` (for ``k = 5000``),
        ``--repair`` (``repair=True``), ``--operator pbmh``; an argument without an option as Python says it, and
        the words only Python needs left out."""
        def words(name, value, after):
            if name == PYTHON_ONLY:
                return after
            option = flag(name)
            if option is None:
                return python_words(name, value, after)
            if value is not None:
                return (option if value == "True" else f"{option} {value.strip(chr(39))}") + after
            return option + (after[2:] if after.startswith(" = ") else after)

        return render(self.template, words)

    def join(self, texts: Iterable) -> Text:
        """``str.join`` that keeps the templates of ``texts``."""
        return Text(self.template.join(getattr(t, "template", str(t)) for t in texts))


def template_of(message) -> str:
    """The template of a ``Text``, or of an error or warning that carries one (``.text``); else ``str(message)``."""
    text = getattr(message, "text", message)
    return getattr(text, "template", str(text))


def render(template: str, words: Callable) -> str:
    """``template`` with each mention and the text after it replaced by ``words(name, value, after)``."""
    return "".join(words(name, value, after) if name else after for name, value, after in mentions(template))


class GisifError(Exception):
    """Base class of every error gisif raises on purpose.

    ``message`` is a template (``named`` marks the Python arguments it names); ``str(error)`` reads as Python,
    ``text`` keeps the template, and ``arguments`` lists the arguments named (with any given explicitly).
    """

    def __init__(self, message: str = "", arguments: tuple[str, ...] = ()):
        self.text = Text(message)
        super().__init__(str(self.text))
        self.arguments = tuple(dict.fromkeys((*arguments, *self.text.arguments)))


class ShapeFileError(GisifError, ValueError):
    """A file could not be read as a shape (missing, unreadable, wrong format, truncated)."""


class InvalidShapeError(GisifError, ValueError):
    """The shape was read but is not a valid input for the method (NaN, bad faces, too few vertices).

    ``findings`` lists each problem (see ``gisif.shapes.validation.Finding``); the message has one line per problem.
    """

    def __init__(self, message: str, findings: list | None = None, arguments: tuple[str, ...] = ()):
        super().__init__(message, arguments)
        self.findings = list(findings or [])


class SolverError(GisifError):
    """The eigensolver failed, did not converge, or returned non-finite eigenpairs."""


class ParameterError(GisifError, ValueError):
    """A parameter is out of range or inconsistent with the input (a ``ValueError``, as numpy raises)."""


class ArgumentTypeError(ParameterError, TypeError):
    """An argument is of the wrong type (a ``TypeError`` too, as numpy and Python raise)."""


class ResourceError(GisifError):
    """The job would need more memory than is available; the message gives the estimate and how to lower it."""


class OutputExistsError(GisifError):
    """An output file exists and ``force`` was not given; nothing was written."""


class MissingExtraError(GisifError):
    """An optional dependency is not installed; the message names the extra that brings it."""


def require(module: str, extra: str, what: str):
    """Import ``module`` or raise ``MissingExtraError`` saying that ``what`` needs ``gisif[extra]``.

    Examples
    --------
    >>> require("math", "viewer", "this example").sqrt(4.0)
    2.0
    >>> require("no_such_module", "viewer", "'gisif render'")
    Traceback (most recent call last):
    ...
    gisif.errors.MissingExtraError: 'gisif render' needs the viewer extra: pip install 'gisif[viewer]'
    """
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError:
        raise MissingExtraError(f"{what} needs the {extra} extra: pip install 'gisif[{extra}]'") from None


class GisifWarning(UserWarning):
    """Something validation reported but allowed (a boundary, duplicate vertex positions, …); ``text`` keeps the
    message's template (``Text``), as ``GisifError.text`` does."""

    def __init__(self, message: str = ""):
        self.text = Text(message)
        super().__init__(str(self.text))


class Interrupted(KeyboardInterrupt):
    """SIGINT or SIGTERM stopped the work; ``signum`` says which, ``message`` what was kept.

    A ``KeyboardInterrupt``, so code that cleans up on Ctrl-C cleans up on SIGTERM too.
    """

    def __init__(self, signum: int = 2, message: str = ""):
        super().__init__(message)
        self.signum = signum
        self.message = message
