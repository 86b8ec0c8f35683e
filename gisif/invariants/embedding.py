"""Symmetry-factored embedding (SFE) and symmetry-factored distance (SFD)."""

from __future__ import annotations

import numpy as np

from ..array_checks import distinct, index_array, real_array
from ..errors import ParameterError, named
from ..shapes.shape import vertex_id

#: Coefficient of variation below which a GISIF counts as nearly constant.
MIN_VARIATION = 0.05


def l2_norms(fields: np.ndarray, mass: np.ndarray) -> np.ndarray:
    """L²(S) norm ``sqrt(fᵀ S f)`` of each column of ``fields``."""
    return np.sqrt(mass @ fields**2)


def weighted_mean_std(fields: np.ndarray, mass: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Area-weighted mean and standard deviation of each column.

    Examples
    --------
    >>> [x.tolist() for x in weighted_mean_std(np.array([[1.0], [3.0]]), np.array([1.0, 1.0]))]
    [[2.0], [1.0]]
    """
    area = mass.sum()
    mean = (mass @ fields) / area
    return mean, np.sqrt(np.maximum(mass @ (fields - mean) ** 2 / area, 0.0))


def nonconstant_columns(fields: np.ndarray, mass: np.ndarray, rtol: float = 1e-6) -> np.ndarray:
    """Indices of the columns that are not constant: area-weighted std > ``rtol`` × L² norm."""
    _, std = weighted_mean_std(fields, mass)
    return np.flatnonzero(std > rtol * l2_norms(fields, mass) / np.sqrt(mass.sum()))


def coefficient_of_variation(fields: np.ndarray, mass: np.ndarray) -> np.ndarray:
    """Area-weighted standard deviation over |mean| of each column.

    Examples
    --------
    >>> coefficient_of_variation(np.array([[1.0, 1.0], [1.0, 3.0]]), np.ones(2)).tolist()
    [0.0, 0.5]
    """
    mean, std = weighted_mean_std(fields, mass)
    return std / np.maximum(np.abs(mean), np.finfo(float).tiny)


def support_fractions(fields: np.ndarray, mass: np.ndarray, level: float = 0.05) -> np.ndarray:
    """Area fraction where each column's magnitude exceeds ``level`` × its maximum magnitude."""
    magnitude = np.abs(fields)
    above = (magnitude > level * magnitude.max(axis=0)).astype(np.float64)  # a float product runs in BLAS: 5× a bool
    return (mass @ above) / mass.sum()


def select_sfe_columns(fields: np.ndarray, mass: np.ndarray, m: int) -> np.ndarray:
    """The first ``m`` non-constant GISIFs (the paper's choice), as column indices.

    A shape with many repeated eigenvalues (a sphere) can have fewer than ``m``
    groups in its first k eigenpairs; then all non-constant GISIFs are used and
    the result is shorter than ``m``.
    """
    if m < 1:
        raise ParameterError(f"{named('m')} = {m} must be at least 1; pass a larger {named('m')}")
    columns = nonconstant_columns(fields, mass)
    if len(columns) == 0:
        raise ParameterError(f"no non-constant GISIF is available for the SFE; pass a larger {named('k')}")
    return columns[:m]


def sfe(fields: np.ndarray, mass: np.ndarray, columns: np.ndarray) -> np.ndarray:
    """Symmetry-factored embedding: the chosen GISIF columns, each divided by its L²(S) norm.

    Parameters
    ----------
    fields : (n, g) GISIFs
    mass : (n,) lumped mass
    columns : indices of the GISIFs to use (see ``select_sfe_columns``)

    Returns
    -------
    (n, len(columns)) float array

    Examples
    --------
    >>> import numpy as np
    >>> f = np.array([[1.0, 1.0], [1.0, 3.0]])
    >>> sfe(f, np.array([0.5, 0.5]), np.array([1])).ravel().round(3).tolist()
    [0.447, 1.342]
    """
    fields = real_array(fields, "fields", 2)
    mass = real_array(mass, "mass", 1, rows=len(fields), low=0, strict=True)
    columns = distinct(index_array(columns, "columns", 1, fields.shape[1]), "columns")
    chosen = fields[:, columns]
    norms = l2_norms(chosen, mass)
    if not norms.all():
        raise ParameterError(f"fields column {columns[np.flatnonzero(norms == 0)[0]]} is zero everywhere; pass "
                             "columns of non-zero fields", arguments=("columns",))
    return chosen / norms


def sfd(embedding: np.ndarray, source: int) -> np.ndarray:
    """Symmetry-factored distance from vertex ``source`` to every vertex, (n,).

    Examples
    --------
    >>> import numpy as np
    >>> sfd(np.array([[0.0], [3.0], [0.0]]), 0).tolist()
    [0.0, 3.0, 0.0]
    >>> sfd(np.zeros((3, 1)), 3)
    Traceback (most recent call last):
    ...
    gisif.errors.ParameterError: source = 3 is not a vertex id; pass an integer in 0..2
    """
    embedding = real_array(embedding, "embedding", 2)
    return np.linalg.norm(embedding - embedding[vertex_id(source, len(embedding))], axis=1)


def sfd_between(embedding: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """SFD between vertex sets: (|a|, |b|) matrix of Euclidean distances in the SFE."""
    A, B = embedding[np.asarray(a)], embedding[np.asarray(b)]
    sq = (A**2).sum(1)[:, None] + (B**2).sum(1)[None, :] - 2 * A @ B.T
    return np.sqrt(np.maximum(sq, 0.0))
