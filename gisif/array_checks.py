"""Array arguments checked where they enter the library, as ``gisif.checks`` checks single values: each function
returns the array as the library uses it, or raises a ``ParameterError`` or an ``ArgumentTypeError`` naming the Python
argument.

Examples
--------
>>> index_array([[0, 3]], "groups", 2, 4, columns=2).tolist()
[[0, 3]]
"""

from __future__ import annotations

import numpy as np

from .checks import shown
from .errors import ArgumentTypeError, ParameterError, named


def real_array(value, argument: str, ndim: int | tuple[int, ...], rows: int | None = None, columns: int | None = None,
               low: float | None = None, strict: bool = False, empty: bool = False) -> np.ndarray:
    """``value`` as a float64 array of ``ndim`` dimensions (one of them, for a tuple), finite, with ``rows`` rows and
    ``columns`` columns where given, every entry ``>= low`` (``> low`` when ``strict``), not empty unless ``empty``.

    Examples
    --------
    >>> real_array([1.0, 2.0], "times", 1, low=0, strict=True).tolist()
    [1.0, 2.0]
    >>> real_array([1.0, np.nan], "times", 1)
    Traceback (most recent call last):
    ...
    gisif.errors.ParameterError: times has 1 NaN or infinite entries; pass finite numbers
    """
    array = _array(value, argument, "biuf", "real numbers")
    _dimensions(array, argument, ndim, rows, columns, empty)
    array = np.asarray(array, dtype=np.float64)
    bad = int(np.count_nonzero(~np.isfinite(array)))
    if bad:
        raise ParameterError(f"{named(argument)} has {bad} NaN or infinite entries; pass finite numbers")
    if low is not None and array.size and (array.min() <= low if strict else array.min() < low):
        raise ParameterError(f"{named(argument)} has entries {'<=' if strict else '<'} {low} (the smallest is "
                             f"{array.min():.3g}); pass values {'>' if strict else '>='} {low}")
    return array


def index_array(value, argument: str, ndim: int, size: int, columns: int | None = None,
                empty: bool = False) -> np.ndarray:
    """``value`` as an int64 array of ``ndim`` dimensions whose entries are ids in ``0..size-1``.

    Examples
    --------
    >>> index_array([[0, 3]], "groups", 2, 4, columns=2).tolist()
    [[0, 3]]
    >>> index_array([-1], "columns", 1, 4)
    Traceback (most recent call last):
    ...
    gisif.errors.ParameterError: columns holds ids outside 0..3 (-1); pass ids in that range
    """
    array = _array(value, argument, "biu", "integers")
    _dimensions(array, argument, ndim, None, columns, empty)
    if array.dtype.kind == "b":
        raise ArgumentTypeError(f"{named(argument)} must be integer ids, not booleans")
    outside = (array < 0) | (array >= size)
    if outside.any():
        raise ParameterError(f"{named(argument)} holds ids outside 0..{size - 1} ({array[outside].flat[0]}); "
                             f"pass ids in "
                             "that range")
    return array.astype(np.int64)


def group_ranges(value, argument: str, size: int) -> np.ndarray:
    """``value`` as (g, 2) half-open ranges ``[start, stop)`` into ``size`` eigenpairs: each non-empty, in increasing
    order, none overlapping another (``ParameterError`` otherwise).

    Examples
    --------
    >>> group_ranges([[0, 1], [1, 4]], "groups", 4).tolist()
    [[0, 1], [1, 4]]
    >>> group_ranges([[0, 2], [1, 3]], "groups", 4)
    Traceback (most recent call last):
    ...
    gisif.errors.ParameterError: groups: range 1 [1, 3) starts before range 0 ends; pass increasing, non-overlapping \
ranges [start, stop)
    """
    ranges = index_array(value, argument, 2, size + 1, columns=2)
    empty = np.flatnonzero(ranges[:, 0] >= ranges[:, 1])
    if len(empty):
        g = empty[0]
        raise ParameterError(f"{named(argument)}: range {g} [{ranges[g, 0]}, {ranges[g, 1]}) is empty or "
                             f"reversed; pass "
                             "ranges [start, stop) with start < stop")
    overlap = np.flatnonzero(ranges[1:, 0] < ranges[:-1, 1])
    if len(overlap):
        g = overlap[0] + 1
        raise ParameterError(f"{named(argument)}: range {g} [{ranges[g, 0]}, {ranges[g, 1]}) starts before "
                             f"range {g - 1} "
                             "ends; pass increasing, non-overlapping ranges [start, stop)")
    return ranges


def distinct(array: np.ndarray, argument: str) -> np.ndarray:
    """``array`` if its entries are distinct; ``ParameterError`` naming the first repeat otherwise."""
    values, counts = np.unique(array, return_counts=True)
    if (counts > 1).any():
        raise ParameterError(f"{named(argument)} lists {values[counts > 1][0]} twice; pass each once")
    return array


def _array(value, argument: str, kinds: str, what: str) -> np.ndarray:
    if value is None or isinstance(value, (str, bytes, dict, set)):
        raise ArgumentTypeError(f"{named(argument)} = {shown(value)} must be an array of "
                                f"{what}")
    try:
        array = np.asarray(value)
    except (TypeError, ValueError) as exc:  # ragged nested lists
        raise ArgumentTypeError(f"{named(argument)} must be an array of {what} "
                                f"({exc})") from None
    if array.dtype.kind not in kinds:
        raise ArgumentTypeError(f"{named(argument)} must be an array of {what}, got "
                                f"{array.dtype}")
    return array


def _dimensions(array: np.ndarray, argument: str, ndim, rows, columns, empty: bool) -> None:
    allowed = (ndim,) if isinstance(ndim, int) else tuple(ndim)
    if array.ndim not in allowed:
        raise ParameterError(f"{named(argument)} must have {' or '.join(map(str, allowed))} dimension(s), got shape "
                             f"{array.shape}")
    if rows is not None and array.shape[0] != rows:
        raise ParameterError(f"{named(argument)} has {array.shape[0]} rows, expected {rows}")
    if columns is not None and array.ndim > 1 and array.shape[1] != columns:
        raise ParameterError(f"{named(argument)} has {array.shape[1]} columns, expected "
                             f"{columns}")
    if not empty and array.size == 0:
        raise ParameterError(f"{named(argument)} is empty")
