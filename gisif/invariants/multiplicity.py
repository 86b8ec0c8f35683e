"""Automatic eigenvalue multiplicities (``--eps auto``): which neighbouring eigenvalues are one.

A fixed threshold ε cannot work everywhere: the tessellation and noise split a
repeated eigenvalue by an amount that grows with λ (up to 0.4 of the Weyl
spacing at the 50th eigenvalue of a shape with 5% edge-length noise), while two
distinct eigenvalues of different symmetry classes can lie 0.002 apart. So the
decision here rests on the eigenfunctions, the evidence the paper's definition
itself points to:

* the squares of the members of a split repeated eigenvalue are *not*
  symmetry invariant, but their sum is; the squares of a simple eigenfunction
  are invariant on their own;
* invariance is tested against a self-map ``M`` of the shape that sends each
  vertex to its best match in a coarse symmetry-factored embedding (groups
  ``ε = MAX_GAP``, which may over-merge but never splits a repeated eigenvalue,
  so its GISIFs are invariant) outside its own neighbourhood, on an area-weighted
  sample of at most ``gisif.invariants.selfmap.SAMPLE`` vertices (all of a smaller shape);
* with ``D_j = φ_j² − φ_j²∘M``, two neighbouring groups A and B are one when
  both are clearly not invariant, ``‖D_A‖/‖f_A‖ > NON_INVARIANT``, and their
  defects cancel, ``‖D_A + D_B‖² / (‖D_A‖² + ‖D_B‖²) ≤ CANCELLATION``
  (two independent defects give ≈ 1). Merges are made best first.

Eigenvalues equal to ``NUMERICAL`` relative precision are always one group;
a gap wider than ``MAX_GAP`` Weyl spacings always separates. A shape whose
coarse GISIFs are all nearly constant (a sphere: every eigenspace sum is
constant) gives no self-map, and gaps alone decide (threshold ``MAX_GAP``).

Each group comes with its evidence and a confidence in [0, 1]: how far the
deciding statistic lies from its threshold on a log scale, 1 at a factor of ten
for the invariance statistics and at a factor of two for gaps (the widest split
measured is 0.4 Weyl spacings); a boundary takes its strongest evidence, a group
the weakest of the decisions that shaped it.
The constants were chosen on the synthetic benchmark
(``scripts/bench/bench_multiplicity.py``), which reports their success rate.
"""

from __future__ import annotations

import numpy as np

from ..array_checks import index_array, real_array
from ..checks import instance
from ..errors import ArgumentTypeError, ParameterError, named
from ..spectral.spectrum import Spectrum
from .embedding import MIN_VARIATION, coefficient_of_variation, l2_norms
from .groups import group_eigenvalues, ranges, weyl_spacing
from .selfmap import EXCLUDE, sample_vertices, sfd_self_map

#: Gap (Weyl units) above which neighbours are never one group; also the coarse grouping.
MAX_GAP = 0.6
#: Relative invariance error above which a group's GISIF is clearly not invariant.
NON_INVARIANT = 0.5
#: Largest cancellation ratio of two groups' invariance defects that merges them.
CANCELLATION = 0.5
#: Relative eigenvalue difference treated as exact equality.
NUMERICAL = 1e-8
#: Self-map neighbourhood excluded around each vertex, as a fraction of √area: twice the SFE's, because the
#: coarse embedding is smoother and a vertex's near matches reach farther.
COARSE_EXCLUDE = 2 * EXCLUDE
#: Number of coarse GISIFs in the embedding that defines the self-map.
MAP_COLUMNS = 15


def confidence(statistic: float, threshold: float, factor: float = 10.0) -> float:
    """``min(1, |log(statistic / threshold)| / log(factor))``: 0 at the threshold, 1 a ``factor`` away.

    Examples
    --------
    >>> confidence(0.03, 0.3), confidence(0.3, 0.3), confidence(0.9, 0.6, factor=2.0)
    (1.0, 0.0, 0.58)
    """
    ratio = max(statistic, 1e-300) / threshold
    return round(float(min(1.0, abs(np.log(ratio)) / np.log(factor))), 2)


def squares_prefix(eigenvectors: np.ndarray) -> np.ndarray:
    """(n, k+1) prefix sums of φ_j²: the GISIF of ``[a, b)`` is ``P[:, b] − P[:, a]``."""
    n = eigenvectors.shape[0]
    return np.concatenate([np.zeros((n, 1)), np.cumsum(eigenvectors**2, axis=1)], axis=1)


class IntervalInvariance:
    """Invariance defects under a self-map ``M`` of the GISIF of any index range ``[a, b)``.

    Both squared norms come from two (k+1)² Gram matrices of prefix sums, so any
    range costs O(1) after an O(n k²) set-up.
    """

    def __init__(self, eigenvectors: np.ndarray, mass: np.ndarray, M: np.ndarray):
        P = squares_prefix(eigenvectors)
        D = P - P[M]
        self._fields = P.T @ (mass[:, None] * P)
        self._defects = D.T @ (mass[:, None] * D)

    @staticmethod
    def _range(G: np.ndarray, a: int, b: int) -> float:
        return max(float(G[a, a] + G[b, b] - 2.0 * G[a, b]), 0.0)

    def defect(self, a: int, b: int) -> float:
        """``‖f − f∘M‖²`` (mass-weighted) of the GISIF of ``[a, b)``."""
        return self._range(self._defects, a, b)

    def relative(self, a: int, b: int) -> float:
        """``‖f − f∘M‖ / ‖f‖`` of the GISIF of ``[a, b)``."""
        return float(np.sqrt(self.defect(a, b) / max(self._range(self._fields, a, b), 1e-300)))

    def cancellation(self, a: int, c: int, b: int) -> float:
        """``‖D_[a,b)‖² / (‖D_[a,c)‖² + ‖D_[c,b)‖²)``: ≈ 1 for independent defects, ≈ 0 when they cancel."""
        return self.defect(a, b) / max(self.defect(a, c) + self.defect(c, b), 1e-300)


def coarse_self_map(spectrum: Spectrum, V: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """The self-map from the coarse GISIFs (``ε = MAX_GAP``) on a vertex sample, or None when all are
    nearly constant.

    Returns ``(ids, M)``: the sampled vertex ids (``gisif.invariants.selfmap.sample_vertices``) and, for each,
    the position in ``ids`` of its partner.
    """
    ids = sample_vertices(spectrum.mass)
    mass = spectrum.mass[ids]
    coarse = group_eigenvalues(spectrum.eigenvalues, MAX_GAP, spectrum.area)
    P = squares_prefix(spectrum.eigenvectors[ids])
    fields = P[:, coarse[:, 1]] - P[:, coarse[:, 0]]
    informative = np.flatnonzero(coefficient_of_variation(fields, mass) > MIN_VARIATION)
    if len(informative) < 2:
        return None
    chosen = fields[:, informative[:MAP_COLUMNS]]
    embedding = chosen / l2_norms(chosen, mass)
    return ids, sfd_self_map(embedding, V[ids], COARSE_EXCLUDE * np.sqrt(spectrum.area))


def _checked_self_map(self_map, n: int) -> tuple[np.ndarray, np.ndarray]:
    """``self_map`` as ``(ids, M)``: vertex ids, and for each the position in ``ids`` of its image."""
    if not isinstance(self_map, (tuple, list)) or len(self_map) != 2:
        raise ArgumentTypeError(f"{named('self_map')} must be a pair (ids, M), not {type(self_map).__name__}")
    ids = index_array(self_map[0], "self_map", 1, n)
    images = index_array(self_map[1], "self_map", 1, len(ids))
    if len(images) != len(ids):
        raise ParameterError(f"{named('self_map')} has {len(ids)} ids and {len(images)} images; pass one image per id")
    return ids, images


def auto_groups(spectrum: Spectrum, V: np.ndarray,
                self_map: tuple[np.ndarray, np.ndarray] | None = None) -> tuple[np.ndarray, list[dict]]:
    """Groups of repeated eigenvalues decided from eigenvalues and eigenfunctions, with evidence.

    Parameters
    ----------
    spectrum : Spectrum
        Ascending eigenpairs (as many as will be grouped).
    V : (n, 3) vertex positions (or points), for the self-map's neighbourhoods.
    self_map : (ids, M), optional
        A known self-map to test invariance against instead of ``coarse_self_map``:
        vertex ids and, for each, the position in ``ids`` of its image (for instance
        a known symmetry, ``(np.arange(n), perm)``).

    Returns
    -------
    groups : (g, 2) int64 array
        Half-open index ranges covering the spectrum, as ``group_eigenvalues`` returns.
    evidence : list of dict
        Per group: ``gap_before``/``gap_after`` (Weyl units), ``invariance`` (relative
        error of the group's GISIF under the self-map; None when gaps decided),
        ``cancellation`` (of the merge that closed the group, None for one eigenvalue),
        ``basis`` (what decided) and ``confidence``.

    Examples
    --------
    >>> from gisif.synthetic import star
    >>> from gisif.spectral.operators import laplace_beltrami
    >>> from gisif.spectral.spectrum import eigenpairs
    >>> s = star().shape
    >>> groups, evidence = auto_groups(eigenpairs(*laplace_beltrami(s), 12), s.V)
    >>> (groups[:, 1] - groups[:, 0]).tolist()
    [1, 2, 2, 1, 1, 2, 2, 1]
    """
    instance(spectrum, Spectrum, "spectrum", "a gisif Spectrum (gisif.eigenpairs or Analysis.spectrum)")
    V = real_array(V, "V", 2, rows=spectrum.eigenvectors.shape[0], columns=3)
    values = spectrum.eigenvalues
    gaps = np.diff(values) / weyl_spacing(spectrum.area)
    equal = np.diff(values) <= NUMERICAL * max(abs(values[-1]), 1.0)
    self_map = coarse_self_map(spectrum, V) if self_map is None else _checked_self_map(self_map, len(V))
    if self_map is None:
        groups = group_eigenvalues(values, MAX_GAP, spectrum.area)
        return groups, _evidence(groups, gaps, equal, None, {})
    ids, M = self_map
    test = IntervalInvariance(spectrum.eigenvectors[ids], spectrum.mass[ids], M)
    bounds = [0] + [b for b in range(1, len(values)) if not equal[b - 1]] + [len(values)]
    merges = {}
    while True:
        candidates = [(test.cancellation(bounds[i], bounds[i + 1], bounds[i + 2]), i)
                      for i in range(len(bounds) - 2)
                      if gaps[bounds[i + 1] - 1] <= MAX_GAP
                      and min(test.relative(bounds[i], bounds[i + 1]),
                              test.relative(bounds[i + 1], bounds[i + 2])) > NON_INVARIANT]
        ratio, i = min(candidates, default=(np.inf, -1))
        if ratio > CANCELLATION:
            break
        merges[(bounds[i], bounds[i + 2])] = ratio
        del bounds[i + 1]
    groups = ranges(bounds[1:-1], len(values))
    return groups, _evidence(groups, gaps, equal, test, merges)


def _evidence(groups: np.ndarray, gaps: np.ndarray, equal: np.ndarray, test: IntervalInvariance | None,
              merges: dict) -> list[dict]:
    """The evidence row of each group (see ``auto_groups``)."""
    rows = []
    for index, (a, b) in enumerate(groups):
        before = float(gaps[a - 1]) if a > 0 else None
        after = float(gaps[b - 1]) if b <= len(gaps) else None
        decisions = [_boundary_confidence(gaps[c - 1], test, groups, index, side)
                     for c, side in ((a, -1), (b, 1)) if 0 < c <= len(gaps)]
        if b - a == 1:
            basis = "one eigenvalue"
        elif bool(equal[a:b - 1].all()):
            basis = "numerically equal"
        elif test is None:
            basis = "gaps only (no informative GISIF to test invariance)"
            decisions += [confidence(float(gaps[a:b - 1].max()), MAX_GAP, factor=2.0)]
        else:
            basis = "invariance"
            decisions += [confidence(merges.get((a, b), CANCELLATION), CANCELLATION)]
        rows.append({
            "gap_before": before,
            "gap_after": after,
            "invariance": None if test is None else test.relative(a, b),
            "cancellation": merges.get((a, b)),
            "basis": basis,
            "confidence": min(decisions, default=1.0),
            "split_after": _split_reason(groups, index, after, test),
        })
    return rows


def _split_reason(groups: np.ndarray, index: int, gap: float | None, test: IntervalInvariance | None) -> str | None:
    """Why group ``index`` and the next one stay apart although ``gap`` (Weyl units) is at most ``MAX_GAP``: one of
    their GISIFs is invariant alone, or their merge does not cancel the non-invariance; None for a wider gap.

    Examples
    --------
    >>> _split_reason(np.array([[0, 1], [1, 2]]), 0, 0.9, None) is None
    True
    """
    if gap is None or gap > MAX_GAP or test is None or index + 1 >= len(groups):
        return None
    (a, b), (_, c) = groups[index], groups[index + 1]
    alone = (test.relative(a, b), test.relative(b, c))
    near = f"kept apart, {gap:.3g} Weyl units apart:"
    if min(alone) <= NON_INVARIANT:
        which = "both GISIFs are" if max(alone) <= NON_INVARIANT else "one GISIF is"
        return (f"{near} {which} invariant alone (relative errors {alone[0]:.2g} and {alone[1]:.2g}, invariant up to "
                f"{NON_INVARIANT})")
    return (f"{near} merging them does not cancel their non-invariance (cancellation "
            f"{test.cancellation(a, b, c):.2g} > {CANCELLATION})")


def _boundary_confidence(gap: float, test: IntervalInvariance | None, groups: np.ndarray, index: int,
                         side: int) -> float:
    """Confidence that the boundary on ``side`` (-1 before, +1 after) of group ``index`` is real.

    Either a gap wider than ``MAX_GAP`` or the invariance test separates; the stronger counts.
    """
    evidence = [confidence(gap, MAX_GAP, factor=2.0)] if gap > MAX_GAP or test is None else []
    if test is not None:
        left, right = (groups[index - 1], groups[index]) if side < 0 else (groups[index], groups[index + 1])
        invariant = min(test.relative(*left), test.relative(*right))
        evidence.append(confidence(invariant, NON_INVARIANT) if invariant <= NON_INVARIANT
                        else confidence(test.cancellation(left[0], left[1], right[1]), CANCELLATION))
    return max(evidence)
