"""Grouping of (numerically) repeated eigenvalues.

Consecutive eigenvalues closer than ``ε · δ`` form one group (the paper's
Eq. 7), where ``δ = 4π / area`` is the mean eigenvalue spacing predicted by
Weyl's law for a closed surface. Measuring ε in units of δ makes one value
work for shapes of any size, scale and resolution: scaling a shape by ``s``
scales both the eigenvalues and δ by ``1/s²``.

A group is a half-open index range ``[start, stop)`` into the sorted spectrum.
"""

from __future__ import annotations

import numpy as np

from ..array_checks import real_array
from ..checks import number
from ..errors import ArgumentTypeError, ParameterError, named

def weyl_spacing(area: float) -> float:
    """Mean eigenvalue spacing ``4π / area`` of a closed surface (Weyl's law ``λ_j ≈ 4πj/A``).

    Examples
    --------
    >>> round(weyl_spacing(4 * np.pi), 12)  # unit sphere
    1.0
    """
    if not area > 0:
        raise ParameterError(f"area must be positive, got {area}")
    return 4.0 * np.pi / area


def group_eigenvalues(eigenvalues: np.ndarray, eps: float, area: float) -> np.ndarray:
    """Split sorted eigenvalues into groups of consecutive values closer than ``eps · 4π/area``.

    Parameters
    ----------
    eigenvalues : (k,) ascending float array
    eps : float
        Threshold in units of the Weyl mean spacing; 0 puts every eigenvalue in its own group.
    area : float
        Surface area (the sum of the lumped mass).

    Returns
    -------
    (g, 2) int64 array
        Half-open index ranges ``[start, stop)`` that cover ``0..k`` in order.

    Examples
    --------
    >>> group_eigenvalues(np.array([0.0, 2.0, 2.001, 2.002, 6.0]), 0.1, 4 * np.pi).tolist()
    [[0, 1], [1, 4], [4, 5]]
    """
    eigenvalues = real_array(eigenvalues, "eigenvalues", 1)
    if isinstance(eps, str):
        raise ArgumentTypeError(f"{named('eps')} = {eps!r} must be a number of Weyl units; "
                                f"{named('eps', 'auto')} decides from the "
                                "eigenfunctions: gisif.auto_groups(spectrum, V)")
    eps = number(eps, "eps", low=0)
    area = number(area, "area", low=0, strict=True)
    if np.any(np.diff(eigenvalues) < 0):
        raise ParameterError("eigenvalues must be sorted ascending")
    return ranges(np.flatnonzero(np.diff(eigenvalues) >= eps * weyl_spacing(area)) + 1, len(eigenvalues))


def ranges(breaks, k: int) -> np.ndarray:
    """(g, 2) int64 half-open groups ``[start, stop)`` covering ``0..k``, split before each index in ``breaks``.

    Examples
    --------
    >>> ranges([1, 4], 5).tolist()
    [[0, 1], [1, 4], [4, 5]]
    """
    bounds = np.concatenate([[0], np.asarray(breaks, dtype=np.int64), [k]])
    return np.column_stack([bounds[:-1], bounds[1:]]).astype(np.int64)


def complete_groups(groups: np.ndarray, k: int) -> np.ndarray:
    """The groups that end at or before index ``k``.

    Grouping a spectrum computed a little beyond ``k`` and keeping only these
    drops a repeated eigenvalue that ``k`` would cut, whose sum of squares would
    not be a GISIF.

    Examples
    --------
    >>> complete_groups(np.array([[0, 1], [1, 4], [4, 9]]), 6).tolist()
    [[0, 1], [1, 4]]
    """
    return groups[groups[:, 1] <= k]


def group_means(eigenvalues: np.ndarray, groups: np.ndarray) -> np.ndarray:
    """Mean eigenvalue of each group."""
    return np.array([eigenvalues[a:b].mean() for a, b in groups])


def multiplicities(groups: np.ndarray) -> np.ndarray:
    """Number of eigenvalues in each group."""
    return groups[:, 1] - groups[:, 0]
