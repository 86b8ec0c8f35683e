"""Arguments checked where they enter the library: each function here returns the value as the library uses it, or
raises a ``ParameterError`` (a ``ValueError``) or an ``ArgumentTypeError`` (a ``TypeError``) that names the Python
argument, says what was found and what to pass. Nothing deeper then meets an ``AttributeError`` or a numpy error.
These checks of single values import no numpy (the command line's option tables use them); the checks of arrays
are ``gisif.array_checks``.

Examples
--------
>>> integer(5, "k", low=1)
5
>>> integer(2.5, "k", low=1)
Traceback (most recent call last):
...
gisif.errors.ArgumentTypeError: k = 2.5 must be an integer
>>> number(-1.0, "t", low=0, strict=True)
Traceback (most recent call last):
...
gisif.errors.ParameterError: t = -1.0 must be > 0; pass a larger t
"""

from __future__ import annotations

import dataclasses
import numbers
import math
import os
import sys
from pathlib import Path

from .errors import ArgumentTypeError, ParameterError, named


def shown(value) -> str:
    """``value`` for a message: short reprs as they are, arrays by their shape and dtype."""
    if getattr(value, "ndim", 0) and hasattr(value, "shape") and hasattr(value, "dtype"):
        return f"an array of shape {value.shape} ({value.dtype})"
    text = repr(value)
    return text if len(text) <= 40 else f"a {type(value).__name__}"


def bool_types() -> tuple[type, ...]:
    """``bool``, and numpy's bool where numpy is loaded (no numpy value exists before it is)."""
    numpy = sys.modules.get("numpy")
    return (bool,) if numpy is None else (bool, numpy.bool_)


def instance(value, kinds, argument: str, what: str):
    """``value`` if it is one of ``kinds``; otherwise ``ArgumentTypeError`` saying it must be ``what``.

    Examples
    --------
    >>> instance("x", dict, "params", "a Params")
    Traceback (most recent call last):
    ...
    gisif.errors.ArgumentTypeError: params = 'x' must be a Params, not str
    """
    if not isinstance(value, kinds):
        raise ArgumentTypeError(f"{named(argument)} = {shown(value)} must be {what}, not {type(value).__name__}")
    return value


def integer(value, argument: str, low: int | None = None, high: int | None = None) -> int:
    """``value`` as an ``int`` (a Python or numpy integer, not a bool) within ``[low, high]``."""
    if isinstance(value, bool_types()) or not isinstance(value, numbers.Integral):
        raise ArgumentTypeError(f"{named(argument)} = {shown(value)} must be an integer")
    value = int(value)
    _within(value, argument, low, high, strict=False, noun="an integer ")
    return value


def number(value, argument: str, low: float | None = None, high: float | None = None, strict: bool = False) -> float:
    """``value`` as a finite ``float`` within ``[low, high]`` (``(low, high)`` when ``strict``)."""
    if isinstance(value, bool_types()) or not isinstance(value, numbers.Real):
        raise ArgumentTypeError(f"{named(argument)} = {shown(value)} must be a real number")
    value = float(value)
    if not math.isfinite(value):
        raise ParameterError(f"{named(argument)} = {value} must be a finite number")
    _within(value, argument, low, high, strict)
    return value


def _within(value, argument: str, low, high, strict: bool, noun: str = "") -> None:
    below = low is not None and (value <= low if strict else value < low)
    above = high is not None and (value >= high if strict else value > high)
    if below or above:
        bound = f"{'>' if strict else '>='} {low:g}" if below else f"{'<' if strict else '<='} {high:g}"
        raise ParameterError(f"{named(argument)} = {value!r} must be {noun}{bound}; pass a "
                             f"{'larger' if below else 'smaller'} "
                             f"{named(argument)}")


def replaced(value, changes: dict, what: str):
    """A copy of the frozen dataclass ``value`` with ``changes`` (validated again by its ``__post_init__``); an
    unknown field is a ``ParameterError`` naming it and listing ``what``'s fields.

    Examples
    --------
    >>> import dataclasses
    >>> @dataclasses.dataclass(frozen=True)
    ... class P:
    ...     k: int = 1
    >>> replaced(P(), {"k": 2}, "example").k
    2
    >>> replaced(P(), {"kk": 2}, "example")
    Traceback (most recent call last):
    ...
    gisif.errors.ParameterError: unknown example parameter(s) kk; use k
    """
    fields = [f.name for f in dataclasses.fields(value)]
    unknown = sorted(set(changes) - set(fields))
    if unknown:
        raise ParameterError(f"unknown {what} parameter(s) {', '.join(unknown)}; use {', '.join(fields)}",
                             arguments=tuple(unknown))
    return dataclasses.replace(value, **changes)


def choice(value, choices: tuple[str, ...], argument: str) -> str:
    """``value`` if it is one of the strings ``choices``; ``ParameterError`` listing them otherwise.

    Examples
    --------
    >>> choice("pbmh", ("cotangent", "pbmh"), "operator")
    'pbmh'
    >>> choice(3, ("cotangent", "pbmh"), "operator")
    Traceback (most recent call last):
    ...
    gisif.errors.ArgumentTypeError: operator = 3 must be one of 'cotangent', 'pbmh'
    """
    if not isinstance(value, str):
        raise ArgumentTypeError(f"{named(argument)} = {shown(value)} must be one of {', '.join(map(repr, choices))}")
    if value not in choices:
        raise ParameterError(f"{named(argument)} = {value!r} is not one of {', '.join(map(repr, choices))}")
    return value


def path(value, argument: str):
    """``value`` as a ``pathlib.Path`` (from a string or an ``os.PathLike``).

    Examples
    --------
    >>> path("out/a.npz", "path").name
    'a.npz'
    >>> path(3, "path")
    Traceback (most recent call last):
    ...
    gisif.errors.ArgumentTypeError: path = 3 must be a file path (a str or os.PathLike), not int
    """
    return Path(instance(value, (str, os.PathLike), argument, "a file path (a str or os.PathLike)"))


def flag(value, argument: str) -> bool:
    """``value`` if it is a bool (or numpy bool), as a bool."""
    return bool(instance(value, bool_types(), argument, "True or False"))


def file_stem(name, argument: str = "name") -> str:
    """``name`` if it can be the stem of an output file: a non-empty string without a path separator or a NUL,
    and not ``.`` or ``..``; otherwise ``ParameterError`` naming ``argument``.

    A shape's name becomes ``OUT/NAME.npz``: a name from data (a file's content, a trimesh's metadata) must never
    reach another folder.

    Examples
    --------
    >>> file_stem("cat.c0")
    'cat.c0'
    >>> file_stem("../../escape")
    Traceback (most recent call last):
    ...
    gisif.errors.ParameterError: name = '../../escape' is not a file stem (it holds a path separator); pass a name \
without '/' or '..'
    """
    if not isinstance(name, str):
        raise ArgumentTypeError(f"{named(argument)} = {name!r} must be a string (a file stem)")
    separators = [sep for sep in (os.sep, os.altsep) if sep]
    problem = ("it is empty" if not name else "it names a folder" if name in (".", "..")
               else "it holds a path separator" if any(sep in name for sep in separators)
               else "it holds a NUL character" if "\0" in name else None)
    if problem:
        raise ParameterError(f"{named(argument)} = {name!r} is not a file stem ({problem}); pass a name without "
                             "'/' or '..'")
    return name
