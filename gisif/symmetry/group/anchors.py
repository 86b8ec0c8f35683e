"""Where the group search starts: anchor vertices, their candidate images, and initial maps.

An *anchor* is a vertex with a large SFD orbit that clearly stands out (a generic point, whose
images tell the group elements apart); its orbit's points are where a symmetry may send it.
A map that sends the anchor to a candidate image starts from matching heat kernels centred at
the two points together with the SFE (both are carried over by such a symmetry).
"""

from __future__ import annotations

import numpy as np

from ...invariants.embedding import sfd
from ...invariants.selfmap import sample_vertices
from ...spectral.spectrum import Spectrum
from ..inputs import SymmetryInput
from ..params import GroupParams
from ..minima import local_minima, orbit_threshold
from ..maps.pointmaps import nearest


def heat_kernels(spectrum: Spectrum, K: int, source: int, times: np.ndarray) -> np.ndarray:
    """(n, len(times)) heat kernels ``k_t(source, ·)`` from the first ``K`` eigenpairs, each divided by its
    value at the source.

    Examples
    --------
    >>> import gisif
    >>> from gisif.synthetic import sphere
    >>> a = gisif.analyze(sphere(2).shape, k=16)
    >>> h = heat_kernels(a.spectrum, 16, 0, np.array([0.1, 0.5]))
    >>> h.shape, bool(np.allclose(h[0], 1.0))
    ((162, 2), True)
    """
    Phi = spectrum.eigenvectors[:, :K]
    weights = np.exp(-np.outer(times, spectrum.eigenvalues[:K]))  # (t, K)
    kernels = (Phi * Phi[source]) @ weights.T
    return kernels / kernels[source]


def initial_map(x: SymmetryInput, source: int, image: int, times: np.ndarray, workers: int = 1) -> np.ndarray:
    """A vertex map sending ``source`` to ``image``: nearest neighbours in heat kernels from the two
    points (weighted ×3) together with the SFE (scaled to unit mean norm).

    Examples
    --------
    >>> import gisif.synthetic
    >>> c = gisif.synthetic.creature(1)
    >>> x, tip = gisif.analyze(c.shape, k=30).symmetry_input(30), int(np.argmax(c.shape.V[:, 1]))
    >>> T = initial_map(x, tip, int(c.perms[1][tip]), np.array([0.01, 0.05]) * x.area)
    >>> bool(np.mean(T == c.perms[1]) > 0.5)
    True
    """
    K = x.basis
    scale = np.sqrt((x.sfe**2).sum(axis=1)).mean()
    here = np.hstack([3.0 * heat_kernels(x.spectrum, K, source, times), x.sfe / scale])
    there = np.hstack([3.0 * heat_kernels(x.spectrum, K, image, times), x.sfe / scale])
    return nearest(here, there, workers)


def candidate_images(embedding: np.ndarray, graph, source: int,
                     candidates: int) -> tuple[np.ndarray, np.ndarray, float]:
    """Local minima of SFD(``source``, ·) other than the source, by increasing SFD, split into those below and
    above the largest ratio gap among the first ``candidates`` (``gisif.symmetry.minima.orbit_threshold``, the
    source left out: on a tessellation that is not symmetric the jump from the source's own 0 would dominate).

    Returns ``below, above, gap``: ``len(below) + 1`` estimates the source's orbit size and ``gap`` (the
    ratio of the first SFD above to the last below, ≥ 1) how clearly the orbit stands out.

    Examples
    --------
    >>> import gisif.synthetic
    >>> from gisif.symmetry.minima import neighbourhood_graph
    >>> s = gisif.synthetic.star(2)
    >>> tip = int(np.argmax(s.shape.V[:, 0]))
    >>> below, above, gap = candidate_images(gisif.analyze(s.shape, k=60).sfe, neighbourhood_graph(s.shape), tip, 256)
    >>> len(below), gap > 1e6  # the four other arm tips, at rounding-error SFD
    (4, True)
    """
    distance = sfd(embedding, source)
    minima = local_minima(distance, graph)
    minima = minima[minima != source]
    minima = minima[np.argsort(distance[minima])]
    noise = 1e-7 * float(np.sqrt((embedding**2).sum(axis=1)).mean())
    if len(minima) < 2:
        return minima, minima[:0], 1.0
    inside = distance[minima] <= orbit_threshold(distance[minima][:candidates], noise)
    below, above = minima[inside], minima[~inside]
    if len(below) == 0 or len(above) == 0:
        return below, above, 1.0
    return below, above, float(distance[above[0]] / max(distance[below[-1]], noise))


def anchor_score(below: np.ndarray, gap: float) -> float:
    """``(len(below) + 1) · log(gap)``: prefers a large orbit that clearly stands out (a generic point).

    Examples
    --------
    >>> anchor_score(np.arange(19), np.e) > anchor_score(np.arange(9), np.e)
    True
    """
    return (len(below) + 1) * float(np.log(gap))


def choose_anchors(x: SymmetryInput, params: GroupParams) -> list[tuple[int, np.ndarray]]:
    """The ``anchors`` best of ``anchor_candidates`` seeded area-weighted vertices by ``anchor_score``, each
    with its candidate images (the SFD minima below its orbit's gap, then those above; at most
    ``max(max_order, max_misses)``).

    Examples
    --------
    >>> import gisif
    >>> from gisif.synthetic import star
    >>> x = gisif.analyze(star(2).shape, k=40).symmetry_input(40)
    >>> [len(images) >= 19 for _, images in choose_anchors(x, GroupParams())]
    [True, True]
    """
    chosen = sample_vertices(x.spectrum.mass, params.anchor_candidates, params.seed)
    scored = []
    for vertex in chosen:
        below, above, gap = candidate_images(x.sfe, x.graph, int(vertex), params.orbit_candidates)
        scored.append((anchor_score(below, gap), int(vertex), np.concatenate([below, above])))
    scored.sort(key=lambda row: -row[0])
    most = max(params.max_order, params.max_misses)
    return [(anchor, images[:most]) for _, anchor, images in scored[:params.anchors]]
