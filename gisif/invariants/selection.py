"""``--select auto``: the SFE's GISIFs chosen as the informative ones that are measurably invariant on the shape.

Invariance is measured under the shape's SFD self-map (``gisif.invariants.selfmap``), the same map
that the automatic multiplicities test against (``gisif.invariants.multiplicity.coarse_self_map``):
``gisif.analysis.pipeline.analyze`` computes it once and passes it to both.
"""

from __future__ import annotations

import numpy as np

from .embedding import (MIN_VARIATION, coefficient_of_variation, l2_norms, nonconstant_columns,
                        select_sfe_columns, sfe, support_fractions)
from .selfmap import EXCLUDE, sample_vertices, sfd_self_map

#: Least area fraction where a GISIF exceeds 5% of its maximum (less: concentrated on a few vertices).
MIN_SUPPORT = 0.05
#: Largest relative invariance error under the shape's SFD self-map of a GISIF that ``--select auto`` keeps.
STABLE = 0.5


def informative_columns(fields: np.ndarray, mass: np.ndarray) -> np.ndarray:
    """Non-constant GISIFs that vary (CoV > ``MIN_VARIATION``) and are not concentrated (support ≥ ``MIN_SUPPORT``)."""
    columns = nonconstant_columns(fields, mass)
    keep = (coefficient_of_variation(fields[:, columns], mass) > MIN_VARIATION) & (
        support_fractions(fields[:, columns], mass) >= MIN_SUPPORT)
    return columns[keep]


def stable_columns(fields: np.ndarray, mass: np.ndarray, V: np.ndarray, m: int,
                   self_map: tuple[np.ndarray, np.ndarray] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """``--select auto``: the informative GISIFs that are measurably invariant on this shape.

    A self-map of the shape (``self_map``, the one the automatic multiplicities used; else the
    first ``m`` informative GISIFs define one: each vertex to its best SFD match farther than
    ``gisif.invariants.selfmap.EXCLUDE``·√area, its likely symmetric partner), on an
    area-weighted sample of at most ``gisif.invariants.selfmap.SAMPLE`` vertices; every
    informative GISIF whose relative error under that map
    ``‖f − f∘M‖/‖f‖`` is below ``STABLE`` is kept, so the number of GISIFs follows
    from the shape: high-frequency GISIFs that noise or asymmetry have broken drop
    out, invariant ones are used however far down the spectrum they are.

    Parameters
    ----------
    fields : (n, g) GISIFs
    mass : (n,) lumped mass
    V : (n, 3) vertex positions, for the self-map's neighbourhoods
    m : int, the least number of GISIFs kept
    self_map : (ids, M), optional
        Sampled vertex ids and, for each, the position in ``ids`` of its partner
        (``gisif.invariants.multiplicity.coarse_self_map``).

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
    >>> columns, errors = stable_columns(a.gisifs, a.spectrum.mass, a.shape.V, m=15)
    >>> bool(len(columns) > 0 and np.nanmax(errors[columns]) < STABLE)
    True
    """
    errors = np.full(fields.shape[1], np.nan)
    candidates = informative_columns(fields, mass)
    if len(candidates) == 0:  # nothing varies enough to define a self-map (a sphere): the paper's choice
        return select_sfe_columns(fields, mass, m), errors
    if self_map is None:
        ids = sample_vertices(mass)
        M = sfd_self_map(sfe(fields, mass, candidates[:m])[ids], V[ids], EXCLUDE * np.sqrt(mass.sum()))
    else:
        ids, M = self_map
    chosen = fields[np.ix_(ids, candidates)]
    errors[candidates] = l2_norms(chosen - chosen[M], mass[ids]) / l2_norms(chosen, mass[ids])
    stable = candidates[errors[candidates] < STABLE]
    if len(stable) < m:
        stable = np.sort(candidates[np.argsort(errors[candidates], kind="stable")[:m]])
    return stable, errors
