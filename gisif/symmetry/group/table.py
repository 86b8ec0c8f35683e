"""The algebra of a set of symmetry maps: compositions, the multiplication table, and the largest
consistent set of elements whose table is a group.

Apart from the search that finds the maps (``gisif.symmetry.group.search``) and from the naming of the
group (``gisif.symmetry.group.names``). Compositions are compared with a ``DiffusionProbe``
(``gisif.symmetry.maps.measures``): ``distances[a, b, c]`` is how far ``maps[a] ∘ maps[b]`` is from ``maps[c]``.
"""

from __future__ import annotations

import numpy as np

from .names import is_group_table
from ..maps.measures import DiffusionProbe

#: A composition farther than this (``DiffusionProbe`` units) from every element matches none: halfway to
#: unrelated maps, which lie near 1 (twice ``GroupParams.same_element``).
NO_MATCH = 0.5


def compose(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The vertex map ``a ∘ b`` (first ``b``, then ``a``).

    Examples
    --------
    >>> compose(np.array([1, 2, 0]), np.array([1, 2, 0])).tolist()
    [2, 0, 1]
    """
    return a[b]


def composition_distances(probe: DiffusionProbe, maps: np.ndarray) -> np.ndarray:
    """``D[a, b, c]``: the ``probe`` distance of ``maps[a] ∘ maps[b]`` to ``maps[c]`` (the table is its argmin
    over c)."""
    return np.array([[probe.distances(compose(a, b), maps) for b in maps] for a in maps])


def group_violations(table: np.ndarray, reverses: np.ndarray, unmatched: np.ndarray | None = None) -> np.ndarray:
    """In how many products that break what a group table must satisfy each element takes part.

    A product ``table[a, b]`` breaks it where ``unmatched[a, b]`` (it is near no element), where it does
    not reverse the orientation exactly when one of ``a``, ``b`` does (orientation is a homomorphism to
    ±1), or where its row or column repeats the entry (no Latin square: two elements would send
    something to the same place). It counts for ``a`` and ``b``, and for the entry only where it is
    repeated (otherwise the entry is merely the element nearest to a product that is missing).

    Examples
    --------
    >>> table = np.array([[0, 1, 2], [1, 0, 2], [2, 2, 0]])  # 1 ∘ 2 = 2 would make 1 the identity
    >>> group_violations(table, np.array([False, False, True])).tolist()  # 0 ∘ 2 repeats column 2's entry too
    [2, 2, 8]
    """
    g = len(table)
    rows, cols = np.indices(table.shape)
    repeated = np.zeros(table.shape, dtype=bool)
    for line in range(g):
        for entries, mark in ((table[line], repeated[line]), (table[:, line], repeated[:, line])):
            values, counts = np.unique(entries, return_counts=True)
            mark |= np.isin(entries, values[counts > 1])
    bad = repeated | (reverses[table] != (reverses[:, None] ^ reverses[None, :]))
    if unmatched is not None:
        bad |= unmatched
    return np.bincount(rows[bad], minlength=g) + np.bincount(cols[bad], minlength=g) + \
        np.bincount(table[repeated], minlength=g)


def consistent_elements(distances: np.ndarray, reverses: np.ndarray, confidence: np.ndarray,
                        no_match: float = NO_MATCH) -> np.ndarray:
    """The elements kept so that their table is a group: least confident violators dropped one at a time.

    The table of the kept elements matches each composition to the nearest kept element
    (``distances``, from ``composition_distances``); a composition farther than ``no_match``
    from every kept element has no match. While it is not a group table
    (``is_group_table``) or has ``group_violations``, the non-identity element of lowest ``confidence``
    (geodesic distortion, independent of how the elements were found) among those taking part is
    dropped, of equal confidence the one in the most violations (among all elements where only
    associativity fails). Then each dropped element, most confident first, returns together with the
    elements it generates with the kept ones (``generated``) where these still form a group. Apart from
    the 0.5 bound no distance bar decides: on the remeshed wheel and octopus, whose tables are right,
    compositions lie up to 0.28 from their match, on TOSCA dog1/dog3, with one wrong element, 0.32–0.34.

    Returns
    -------
    (g',) int array of the kept indices, the identity (0) first

    Examples
    --------
    >>> D = np.full((3, 3, 3), 1.0)
    >>> products = [(0, 0, 0), (0, 1, 1), (1, 0, 1), (0, 2, 2), (2, 0, 2), (1, 1, 0), (2, 2, 0), (1, 2, 2), (2, 1, 2)]
    >>> for a, b, c in products:
    ...     D[a, b, c] = 0.1
    >>> consistent_elements(D, np.array([False, False, True]), np.array([1.0, 0.94, 0.99])).tolist()
    [0, 2]
    """
    keep = np.arange(len(distances))
    while (counts := _violations(distances, reverses, keep, no_match)) is not None:
        counts[0] = 0
        candidates = np.flatnonzero(counts) if counts.any() else np.arange(1, len(keep))
        worst = np.lexsort((-counts[candidates], confidence[keep][candidates]))[0]
        keep = np.delete(keep, candidates[worst])
    for e in sorted(np.setdiff1d(np.arange(len(distances)), keep), key=lambda e: -confidence[e]):
        if e not in keep and (larger := generated(distances, np.append(keep, e), no_match)) is not None \
                and _violations(distances, reverses, larger, no_match) is None:
            keep = larger
    return np.sort(keep)


def generated(distances: np.ndarray, elements: np.ndarray, no_match: float = NO_MATCH) -> np.ndarray | None:
    """``elements`` and every product of them, matched among all (``distances``), until closed; None where a
    product is farther than ``no_match`` from every element.

    Examples
    --------
    >>> D = np.full((3, 3, 3), 1.0)
    >>> products = [(0, 0, 0), (0, 1, 1), (1, 0, 1), (1, 1, 2), (0, 2, 2), (2, 0, 2), (2, 2, 1), (1, 2, 0), (2, 1, 0)]
    >>> for a, b, c in products:
    ...     D[a, b, c] = 0.0  # C3: 1 ∘ 1 = 2
    >>> generated(D, np.array([0, 1])).tolist()
    [0, 1, 2]
    """
    group = np.unique(elements)
    while True:
        products = distances[np.ix_(group, group)]
        if (products.min(axis=2) > no_match).any():
            return None
        larger = np.union1d(group, products.argmin(axis=2))
        if len(larger) == len(group):
            return group
        group = larger


def _violations(distances: np.ndarray, reverses: np.ndarray, keep: np.ndarray, no_match: float) -> np.ndarray | None:
    """``group_violations`` of the table of the ``keep`` elements; None where it is a group table."""
    table, error = kept_table(distances, keep)
    counts = group_violations(table, reverses[keep], error > no_match)
    return None if not counts.any() and is_group_table(table) else counts


def kept_table(distances: np.ndarray, keep: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The multiplication table of the ``keep`` elements (each composition's nearest among them, as positions
    in ``keep``) and each composition's distance to that match."""
    among = distances[np.ix_(keep, keep, keep)]
    return among.argmin(axis=2), among.min(axis=2)
