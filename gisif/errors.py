"""One exception family for everything a user can get wrong.

Every error says what was found, where, and what to do. Bad arguments and files are also ``ValueError`` (and a
wrong type a ``TypeError``), so code written for numpy's errors catches gisif's. The CLI prints
``str(error)`` on one line and exits with status 2; it never shows a
traceback for these (``--debug`` does).
"""


class GisifError(Exception):
    """Base class of every error gisif raises on purpose.

    ``arguments`` names the Python arguments the message mentions (e.g. ``("k",)``),
    so that the command line can say its own option names instead.
    """

    def __init__(self, message: str = "", arguments: tuple[str, ...] = ()):
        super().__init__(message)
        self.arguments = tuple(arguments)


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
    """Something validation reported but allowed (a boundary, duplicate vertex positions, …)."""


class Interrupted(KeyboardInterrupt):
    """SIGINT or SIGTERM stopped the work; ``signum`` says which, ``message`` what was kept.

    A ``KeyboardInterrupt``, so code that cleans up on Ctrl-C cleans up on SIGTERM too.
    """

    def __init__(self, signum: int = 2, message: str = ""):
        super().__init__(message)
        self.signum = signum
        self.message = message
