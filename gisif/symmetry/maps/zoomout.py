"""The one refinement driver of self-maps: ZoomOut (Melzi et al. 2019) with a projection step.

Alternately, the functional map of the current point map is fitted on a growing
basis and replaced by its projection onto the maps a symmetry can have (block
orthogonal along the eigenvalue groups for the group search, an orthogonal
involution for a mirror: ``gisif.symmetry.maps.fmaps``), and the point map of that
functional map is taken. The iteration runs on a vertex sample; ``full_map`` maps
every vertex from the last functional map.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ...spectral.spectrum import Spectrum
from .fmaps import functional_map, sample_gram
from .pointmaps import point_map

#: A projection step: a fitted functional map in, the nearest map of the wanted kind out.
Projection = Callable[[np.ndarray], np.ndarray]


def growing_schedule(start: int, stop: int, growth: float, boundaries: np.ndarray | None = None) -> list[int]:
    """Basis sizes from ``start`` to ``stop``, each about ``growth`` times the one before (at least one more);
    with ``boundaries`` (ascending group ends) each size is moved up to the next boundary, so no size cuts a group.

    Examples
    --------
    >>> growing_schedule(6, 20, 1.25)
    [6, 8, 10, 12, 15, 19, 20]
    >>> growing_schedule(6, 20, 1.25, np.array([1, 3, 7, 8, 12, 16, 20]))
    [7, 12, 16, 20]
    """
    def snapped(K: int) -> int:
        if boundaries is None:
            return min(K, stop)
        above = boundaries[boundaries >= K]
        return int(min(above[0], stop)) if len(above) else stop

    sizes, K = [], snapped(start)
    while K < stop:
        sizes.append(K)
        K = snapped(max(K + 1, int(round(growth * K))))
    return sizes + [stop]


def zoomout(spectrum: Spectrum, T: np.ndarray, schedule: list[int], project: Projection, ids: np.ndarray,
           workers: int = 1, until_fixed: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """ZoomOut on the vertex sample ``ids``: for each basis size ``K`` of ``schedule``, the functional map of
    ``T`` fitted on the sample (``functional_map``), projected (``project``), and the point map of the
    result among the sample (``point_map``).

    With ``until_fixed`` the iterations at the last size stop once the sample's images no longer change.

    Returns
    -------
    T : (n,) int array, the map with the sample's images refined (the other vertices as given)
    C : (K, K) float array, the last projected functional map

    Examples
    --------
    >>> from gisif.synthetic import creature
    >>> from gisif.spectral.operators import laplace_beltrami
    >>> from gisif.spectral.spectrum import eigenpairs
    >>> from gisif.symmetry.maps.fmaps import nearest_involution
    >>> c = creature(1)
    >>> spectrum = eigenpairs(*laplace_beltrami(c.shape), 30)
    >>> ids = np.arange(c.shape.n_vertices)
    >>> T, C = zoomout(spectrum, c.perms[1], growing_schedule(6, 30, 1.25), nearest_involution, ids)
    >>> bool(np.mean(T == c.perms[1]) > 0.95), C.shape
    (True, (30, 30))
    """
    T = T.copy()
    C = np.zeros((0, 0))
    gram = sample_gram(spectrum, ids, max(schedule))  # once for the whole schedule
    for step, K in enumerate(schedule):
        C = project(functional_map(spectrum, T, K, ids, gram))
        before = T[ids]
        T[ids] = point_map(spectrum, C, ids, ids, workers)
        if until_fixed and step > 0 and K == schedule[-1] and np.array_equal(before, T[ids]):
            break
    return T, C


def full_map(spectrum: Spectrum, C: np.ndarray, workers: int = 1) -> np.ndarray:
    """Every vertex's image under the functional map ``C`` (``point_map`` over all vertices)."""
    return point_map(spectrum, C, workers=workers)
