"""Symmetry-factored embedding (SFE) and symmetry-factored distance (SFD)."""

from __future__ import annotations

import numpy as np

from ..errors import ParameterError
from ..shapes.shape import vertex_id

DEFAULT_M = 15

#: Ways to choose the SFE's GISIFs: the paper's first m, or the informative, measurably invariant ones.
SELECTIONS = ("first", "auto")
#: Coefficient of variation below which a GISIF counts as nearly constant.
MIN_VARIATION = 0.05
#: Least area fraction where a GISIF exceeds 5% of its maximum (less: concentrated on a few vertices).
MIN_SUPPORT = 0.05
#: Largest relative invariance error under the shape's SFD self-map of a GISIF that ``--select auto`` keeps.
STABLE = 0.5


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
    return (mass @ (magnitude > level * magnitude.max(axis=0))) / mass.sum()


def informative_columns(fields: np.ndarray, mass: np.ndarray) -> np.ndarray:
    """Non-constant GISIFs that vary (CoV > ``MIN_VARIATION``) and are not concentrated (support ≥ ``MIN_SUPPORT``)."""
    columns = nonconstant_columns(fields, mass)
    keep = (coefficient_of_variation(fields[:, columns], mass) > MIN_VARIATION) & (
        support_fractions(fields[:, columns], mass) >= MIN_SUPPORT)
    return columns[keep]


def stable_columns(fields: np.ndarray, mass: np.ndarray, V: np.ndarray, m: int = DEFAULT_M
                   ) -> tuple[np.ndarray, np.ndarray]:
    """``--select auto``: the informative GISIFs that are measurably invariant on this shape.

    The first ``m`` informative GISIFs define an SFD self-map (each vertex to its
    best match farther than ``gisif.invariants.selfmap.EXCLUDE``·√area, its likely symmetric
    partner), on an area-weighted sample of at most ``gisif.invariants.selfmap.SAMPLE``
    vertices; every informative GISIF whose relative error under that map
    ``‖f − f∘M‖/‖f‖`` is below ``STABLE`` is kept, so the number of GISIFs follows
    from the shape: high-frequency GISIFs that noise or asymmetry have broken drop
    out, invariant ones are used however far down the spectrum they are.

    Returns
    -------
    columns : int array
        Chosen GISIF indices, ascending (the ``m`` informative ones with the smallest
        errors when fewer pass, so the SFE never becomes empty or shorter than the paper's; the
        first ``m`` non-constant ones, as ``select_sfe_columns``, when no GISIF is informative,
        as on a sphere, whose eigenspace sums are all constant).
    errors : float array
        The invariance error of every GISIF (NaN for the uninformative ones).

    Examples
    --------
    >>> from gisif.analysis.pipeline import analyze
    >>> from gisif.synthetic import creature
    >>> a = analyze(creature(2).shape, k=40)
    >>> columns, errors = stable_columns(a.gisifs, a.spectrum.mass, a.shape.V)
    >>> bool(len(columns) > 0 and np.nanmax(errors[columns]) < STABLE)
    True
    """
    from .selfmap import EXCLUDE, sample_vertices, sfd_self_map

    errors = np.full(fields.shape[1], np.nan)
    candidates = informative_columns(fields, mass)
    if len(candidates) == 0:  # nothing varies enough to define a self-map (a sphere): the paper's choice
        return select_sfe_columns(fields, mass, m), errors
    ids = sample_vertices(mass)
    M = sfd_self_map(sfe(fields, mass, candidates[:m])[ids], V[ids], EXCLUDE * np.sqrt(mass.sum()))
    chosen = fields[np.ix_(ids, candidates)]
    errors[candidates] = l2_norms(chosen - chosen[M], mass[ids]) / l2_norms(chosen, mass[ids])
    stable = candidates[errors[candidates] < STABLE]
    if len(stable) < m:
        stable = np.sort(candidates[np.argsort(errors[candidates], kind="stable")[:m]])
    return stable, errors


def select_sfe_columns(fields: np.ndarray, mass: np.ndarray, m: int = DEFAULT_M) -> np.ndarray:
    """The first ``m`` non-constant GISIFs (the paper's choice), as column indices.

    A shape with many repeated eigenvalues (a sphere) can have fewer than ``m``
    groups in its first k eigenpairs; then all non-constant GISIFs are used and
    the result is shorter than ``m``.
    """
    if m < 1:
        raise ParameterError(f"m = {m} must be at least 1; pass a larger m", arguments=("m",))
    columns = nonconstant_columns(fields, mass)
    if len(columns) == 0:
        raise ParameterError("no non-constant GISIF is available for the SFE; pass a larger k", arguments=("k",))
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
    chosen = fields[:, columns]
    return chosen / l2_norms(chosen, mass)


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
    return np.linalg.norm(embedding - embedding[vertex_id(source, len(embedding))], axis=1)


def sfd_between(embedding: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """SFD between vertex sets: (|a|, |b|) matrix of Euclidean distances in the SFE."""
    A, B = embedding[np.asarray(a)], embedding[np.asarray(b)]
    sq = (A**2).sum(1)[:, None] + (B**2).sum(1)[None, :] - 2 * A @ B.T
    return np.sqrt(np.maximum(sq, 0.0))
