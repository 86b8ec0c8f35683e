"""Every intrinsic symmetry of a shape as a vertex map and a functional map, and the group they form.

An intrinsic symmetry ``g`` maps every eigenspace of the Laplace–Beltrami
operator onto itself by an orthogonal transformation, so its functional map is
block diagonal along the (certified complete) eigenvalue groups with orthogonal
blocks. The search:

1. an *anchor* vertex with the largest SFD orbit (a generic point, whose images
   tell the group elements apart) and the orbit's points as candidate images;
2. for each candidate image ``y`` an initial vertex map matching heat kernels
   centred at the anchor and at ``y`` together with the SFE (both are carried
   over by a symmetry sending the anchor to ``y``);
3. a ZoomOut-style refinement (Melzi et al. 2019) whose functional maps are
   block orthogonal (``orthogonal_fit``): on the whole basis at once (growing
   the basis from a few eigenfunctions would lose what only the higher ones see,
   such as the two sheets of a thin slab), and from ``REFINE_COARSE``
   eigenfunctions upwards when that fails on a mesh that is not exactly symmetric;
4. verification: the relative residual of the eigenspaces under the map
   (``eigenspace_residual``), 0 for an exact symmetry, accepted up to
   ``acceptance_threshold`` (a multiple of the best element's);
5. after the anchor's candidates, unless an exact element was found (an exactly symmetric
   mesh, where every candidate converges at once: the exact synthetic shapes lose no element
   without this step; a 5.7k-vertex star, order 20: 86.9 s → 44.3 s for the whole command),
   gisif mirror's map (``gisif.symmetry.mirror.mirror_maps``: raw
   SFD matches refined among involutions on ``refine_k`` eigenpairs) as one more: on a
   nearly bilateral shape (FAUST, TOSCA) the anchors' maps do not always converge to the
   mirror, this one does; it replaces a known element whose map has a larger residual.
   Where nothing but the identity was found it is accepted by
   gisif mirror's own test (``map_report``: reverses the orientation, fixes at most 30% of
   the area) even above the residual bar: true mirrors of bent TOSCA cats and of FAUST 044
   have residuals 0.46–0.49, above any bar that rejects the remeshed wheel's wrong
   elements (0.348);
6. closure: compositions of the elements found that match none of them are
   refined and verified as further candidates, until the set is closed;
7. polish: every orientation-reversing involution that is not exact is refined
   by gisif mirror's refinement (``gisif.symmetry.mirror.refine_mirror``, involutions on
   ``refine_k`` eigenpairs), kept where it stays the same element, reverses the
   orientation and passes the residual bar (``polished_mirrors``).

8. a group: the multiplication table matches each composition to the nearest
   element; while it is not a group table (a row or column repeats an entry, a
   product's orientation is not its factors', or it is not associative), the
   least confident element taking part is dropped, and dropped elements return
   with what they generate where that is still a group (``consistent_elements``;
   not when the search stopped at ``max_order``). On TOSCA dog1 and dog3 this drops
   a wrong orientation-preserving map that had passed the residual bar.

``point_group_name`` names the table from it, which elements reverse
orientation and which have fixed points.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from scipy.spatial import cKDTree

from ..errors import ParameterError
from ..invariants.embedding import sfd
from ..invariants.selfmap import EXCLUDE, sample_vertices, sfd_self_map
from ..shapes.shape import compact_repr
from ..spectral.spectrum import Spectrum
from .group_names import element_orders, is_group_table, point_group_name
from .mirror import (REFINE_K, check_refine_k, functional_map, map_report, point_map, refine_mirror,
                     refinement_spectrum, symmetry_functional_map)
from .orbits import local_minima, neighbourhood_graph, orbit_threshold

#: Largest group ``symmetries`` looks for (``gisif symmetries --max-order``).
MAX_ORDER = 120

#: Anchor candidates (area-weighted, seeded) whose orbits are compared to choose the anchor.
ANCHOR_CANDIDATES = 16

#: Anchors (the best by ``anchor_score``) whose candidate images are tried.
ANCHORS = 2

#: SFD minima of an anchor among which its orbit's gap is looked for.
ORBIT_CANDIDATES = 256

#: The search for new elements ends after this many candidate images in a row fail.
MAX_MISSES = 10

#: Heat kernel times of the initial maps, in units of the area.
HEAT_TIMES = (0.005, 0.02, 0.08)

#: Vertices the refinement iterates on (every vertex is mapped once at the end).
REFINE_SAMPLE = 2500

#: Where a refinement that failed on the whole basis starts again, growing it (ZoomOut's schedule).
REFINE_COARSE = 8

#: Iterations on the whole basis that end the refinement.
REFINE_FINAL = 3

#: Eigenfunctions up to which functional maps are block orthogonal along the groups (``orthogonal_fit``).
VERIFY_K = 30

#: An element is accepted when its residual is at most this many times the best non-identity element's.
RESIDUAL_RATIO = 4.0

#: ... or at most this (the residual of an exact symmetry is rounding error).
RESIDUAL_FLOOR = 1e-6

#: Largest eigenspace residual of an accepted symmetry (``acceptance_threshold``).
MAX_RESIDUAL = 0.3

#: Diffusion time (units of the area) of the coordinates that tell group elements apart (``DiffusionProbe``).
PROBE_TIME = 0.002

#: Vertices (area-weighted, seeded) on which maps are compared.
PROBE_SAMPLE = 100

#: Two maps are the same element when their images are this close (``DiffusionProbe.distance``).
SAME_ELEMENT = 0.25

#: A composition farther than this from every element matches none (halfway to unrelated maps, which lie near 1).
NO_MATCH = 2 * SAME_ELEMENT


@dataclass(frozen=True, eq=False)
class Symmetries:
    """The intrinsic symmetries of a shape, the identity first.

    Attributes
    ----------
    maps : (g, n) int array, ``maps[e, i]`` the vertex element ``e`` sends vertex ``i`` to
    functional_maps : (g, K, K) float array, block diagonal on the first ``K`` eigenfunctions,
        ``Φ_K[maps[e]] ≈ Φ_K C_e``
    orders : (g,) int array, the order of each element in the group table
    reverses : (g,) bool array, whether the element reverses orientation
    fixed_points : (g,) int array, vertices mapped within half a mean edge length of themselves
    residual : (g,) float array, the eigenspace residual (``eigenspace_residual``)
    distortion : (g,) float array, mean ``|d(x, y) − d(Tx, Ty)| / √area`` (geodesic)
    confidence : (g,) float array in [0, 1]: 1 for the identity's distortion, 0 for a random map's
    table : (g, g) int array, ``table[a, b]`` the element nearest to ``maps[a] ∘ maps[b]``
    closure_error : float, the largest ``DiffusionProbe`` distance of a composition to its match
    name : str, the point group's Schoenflies name or ``"unknown"``
    params : dict, what produced the result; ``dropped_residuals`` lists the residuals of maps that passed the
        residual bar but were dropped because no group table holds them with the others (``consistent_elements``;
        ``group_checked`` is False where the search stopped at ``max_order`` and that check was skipped)
    """

    maps: np.ndarray
    functional_maps: np.ndarray
    orders: np.ndarray
    reverses: np.ndarray
    fixed_points: np.ndarray
    residual: np.ndarray
    distortion: np.ndarray
    confidence: np.ndarray
    table: np.ndarray
    closure_error: float
    name: str
    params: dict = field(default_factory=dict)

    def __repr__(self) -> str:
        return compact_repr("Symmetries", name=self.name, order=self.order, maps=self.maps,
                            closure_error=float(self.closure_error))

    @property
    def order(self) -> int:
        """Number of elements found."""
        return len(self.maps)

    def as_arrays(self) -> dict:
        """Everything as named arrays (``gisif symmetries --out FILE.npz``); ``params`` as JSON text."""
        from ..files import to_json

        return {"maps": self.maps, "functional_maps": self.functional_maps, "orders": self.orders,
                "reverses": self.reverses, "fixed_points": self.fixed_points, "residual": self.residual,
                "distortion": self.distortion, "confidence": self.confidence, "table": self.table,
                "closure_error": np.float64(self.closure_error), "name": np.str_(self.name),
                "params": np.str_(to_json(self.params))}


def heat_kernels(spectrum: Spectrum, K: int, source: int, times: np.ndarray) -> np.ndarray:
    """(n, len(times)) heat kernels ``k_t(source, ·)`` from the first ``K`` eigenpairs, each divided by its
    value at the source.

    Examples
    --------
    >>> from gisif.synthetic import sphere
    >>> from gisif.analysis.pipeline import analyze
    >>> a = analyze(sphere(2).shape, k=16)
    >>> h = heat_kernels(a.spectrum, 16, 0, np.array([0.1, 0.5]))
    >>> h.shape, bool(np.allclose(h[0], 1.0))
    ((162, 2), True)
    """
    Phi = spectrum.eigenvectors[:, :K]
    weights = np.exp(-np.outer(times, spectrum.eigenvalues[:K]))  # (t, K)
    kernels = (Phi * Phi[source]) @ weights.T
    return kernels / kernels[source]


def initial_map(spectrum: Spectrum, K: int, embedding: np.ndarray, source: int, image: int,
                times: np.ndarray) -> np.ndarray:
    """A vertex map sending ``source`` to ``image``: nearest neighbours in heat kernels from the two
    points (weighted ×3) together with the SFE (scaled to unit mean norm)."""
    scale = np.sqrt((embedding**2).sum(axis=1)).mean()
    here = np.hstack([3.0 * heat_kernels(spectrum, K, source, times), embedding / scale])
    there = np.hstack([3.0 * heat_kernels(spectrum, K, image, times), embedding / scale])
    return cKDTree(there).query(here)[1]


def group_boundary(groups: np.ndarray, K: int, up: bool) -> int:
    """The group boundary nearest to ``K`` from above (``up``) or below, within the groups' range.

    Examples
    --------
    >>> g = np.array([[0, 1], [1, 3], [3, 4], [4, 7]])
    >>> group_boundary(g, 2, up=True), group_boundary(g, 6, up=False), group_boundary(g, 9, up=True)
    (3, 4, 7)
    """
    stops = groups[:, 1]
    if up:
        above = stops[stops >= K]
        return int(above[0]) if len(above) else int(stops[-1])
    below = stops[stops <= K]
    return int(below[-1]) if len(below) else int(stops[0])


def refine_schedule(groups: np.ndarray, start: int | None = None) -> list[int]:
    """Basis sizes of the refinement: group boundaries from ``start`` (all groups by default) growing by
    about 1.4× to all groups, then ``REFINE_FINAL`` iterations on all of them.

    Examples
    --------
    >>> refine_schedule(np.array([[i, i + 1] for i in range(40)]), 8)
    [8, 11, 15, 21, 29, 40, 40, 40]
    """
    start = int(groups[-1, 1]) if start is None else start
    K, top, schedule = group_boundary(groups, start, up=True), int(groups[-1, 1]), []
    while K < top:
        schedule.append(K)
        K = group_boundary(groups, max(K + 1, int(round(1.4 * K))), up=True)
    return schedule + [top] * REFINE_FINAL


def orthogonal_fit(spectrum: Spectrum, groups: np.ndarray, T: np.ndarray, K: int, ids: np.ndarray | None = None,
                   constrained: int | None = None) -> np.ndarray:
    """Functional map of ``T`` on ``K`` eigenfunctions, block orthogonal along the groups up to ``constrained``
    eigenfunctions (``VERIFY_K``) and one orthogonal block beyond (``symmetry_functional_map`` where the
    groups can be trusted; the higher eigenvalues of a shape that is only nearly symmetric split and mix).

    Examples
    --------
    >>> from gisif.synthetic import star
    >>> from gisif.analysis.pipeline import analyze
    >>> s = star(2)
    >>> a = analyze(s.shape, k=40)
    >>> C = orthogonal_fit(a.spectrum, a.groups, s.perms[2], 40)
    >>> bool(np.allclose(C @ C.T, np.eye(40)) and np.allclose(a.spectrum.eigenvectors[s.perms[2]],
    ...                                                       a.spectrum.eigenvectors @ C))
    True
    """
    head = group_boundary(groups, min(K, VERIFY_K if constrained is None else constrained), up=False)
    C = np.zeros((K, K))
    C[:head, :head] = symmetry_functional_map(spectrum, groups, T, head, ids)
    if head < K:
        U, _, Wt = np.linalg.svd(functional_map(spectrum, T, K, ids)[head:, head:])
        C[head:, head:] = U @ Wt
    return C


def refine_symmetry(spectrum: Spectrum, groups: np.ndarray, T: np.ndarray, ids: np.ndarray,
                    start: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """ZoomOut refinement of a vertex map with block-orthogonal functional maps.

    Iterates on the vertex sample ``ids`` over ``refine_schedule(groups, start)`` (stopping early when an
    iteration on the whole basis leaves the sample's images unchanged) and maps every vertex from the last
    functional map.

    Returns
    -------
    T : (n,) int array
    C : (K, K) block-orthogonal functional map of ``T`` on every group
    """
    T = T.copy()
    schedule = refine_schedule(groups, start)
    for step, K in enumerate(schedule):
        C = orthogonal_fit(spectrum, groups, T, K, ids)
        before = T[ids]
        T[ids] = point_map(spectrum, C, ids)
        if K == schedule[-1] and step > 0 and np.array_equal(before, T[ids]):
            break  # a fixed point on the whole basis: more iterations change nothing
    T = point_map(spectrum, C)
    K = int(groups[-1, 1])
    return T, symmetry_functional_map(spectrum, groups, T, K)


def eigenspace_residual(spectrum: Spectrum, groups: np.ndarray, T: np.ndarray) -> float:
    """How far ``T`` is from mapping the eigenspaces onto themselves: ``‖Φ[T] − Φ C‖_S / ‖Φ‖_S`` over every
    group, with ``C = orthogonal_fit(T)`` (block orthogonal up to ``VERIFY_K`` eigenfunctions, one orthogonal
    block beyond). 0 for an exact symmetry, about √2 for a map unrelated to the eigenspaces; the whole basis
    is needed, as the low eigenfunctions alone may not tell some symmetric points apart.

    Examples
    --------
    >>> from gisif.synthetic import star
    >>> from gisif.analysis.pipeline import analyze
    >>> s = star(2)
    >>> a = analyze(s.shape, k=30)
    >>> eigenspace_residual(a.spectrum, a.groups, s.perms[3]) < 1e-6
    True
    """
    K = int(groups[-1, 1])
    Phi = spectrum.eigenvectors[:, :K]
    difference = Phi[T] - Phi @ orthogonal_fit(spectrum, groups, T, K)
    return float(np.sqrt((spectrum.mass @ difference**2).sum() / K))


def compose(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The vertex map ``a ∘ b`` (first ``b``, then ``a``).

    Examples
    --------
    >>> compose(np.array([1, 2, 0]), np.array([1, 2, 0])).tolist()
    [2, 0, 1]
    """
    return a[b]


class DiffusionProbe:
    """Compares vertex maps by where they send a vertex sample, in diffusion coordinates.

    The coordinates are ``exp(−λ t / 2) φ(x)`` over the spectrum (``t = PROBE_TIME·area``),
    whose distances are diffusion distances: intrinsic, so the two sheets of a
    thin slab are far apart although close in space. ``distance(a, b)`` is the mean
    distance between the images of the sample under ``a`` and ``b``, divided by the
    mean distance between random vertex pairs (about 1 for unrelated maps). On the
    exact synthetic shapes two distinct symmetries are at least 0.45 apart.

    Examples
    --------
    >>> from gisif.synthetic import star
    >>> from gisif.analysis.pipeline import analyze
    >>> s = star(2)
    >>> probe = DiffusionProbe(analyze(s.shape, k=40).spectrum)
    >>> probe.distance(s.perms[0], s.perms[0]), probe.distance(s.perms[0], s.perms[1]) > 0.3
    (0.0, True)
    """

    def __init__(self, spectrum: Spectrum, time: float = PROBE_TIME, count: int = PROBE_SAMPLE, seed: int = 0):
        self.coordinates = spectrum.eigenvectors * np.exp(-0.5 * time * spectrum.area * spectrum.eigenvalues)
        self.ids = sample_vertices(spectrum.mass, count, seed)
        rng = np.random.default_rng(seed)
        i, j = rng.integers(0, len(spectrum.mass), (2, 2000))
        self.scale = float(np.linalg.norm(self.coordinates[i] - self.coordinates[j], axis=1).mean())

    def distances(self, T: np.ndarray, maps: np.ndarray) -> np.ndarray:
        """``distance(T, m)`` for every row ``m`` of ``maps`` (0 where they agree on every sample vertex)."""
        same = (maps[:, self.ids] == T[self.ids]).all(axis=1)
        if same.any():  # exact maps: no need for coordinates
            return np.where(same, 0.0, np.inf)
        X = self.coordinates
        gaps = np.linalg.norm(X[maps[:, self.ids]] - X[T[self.ids]][None], axis=2)
        return gaps.mean(axis=1) / self.scale

    def distance(self, a: np.ndarray, b: np.ndarray) -> float:
        """Mean diffusion distance between the sample's images under ``a`` and ``b``, relative to random pairs."""
        return float(self.distances(a, b[None])[0])


def orientation_reverses(shape, T: np.ndarray, ids: np.ndarray, neighbours: int = 12) -> bool:
    """Whether the vertex map ``T`` reverses the surface's orientation.

    At each vertex of ``ids`` the differential of ``T`` is fitted (least squares)
    from its ``neighbours`` nearest vertices, in tangent frames oriented by the
    vertex normals at the vertex and at its image; the map reverses orientation
    when the majority of these 2×2 determinants is negative. Needs a consistently
    oriented mesh.

    Examples
    --------
    >>> from gisif.synthetic import star
    >>> s = star(2)
    >>> ids = np.arange(0, s.shape.n_vertices, 7)
    >>> [orientation_reverses(s.shape, s.perms[e], ids) for e in (0, 1, s.order - 1)]
    [False, False, True]
    """
    import igl

    V = shape.V
    N = igl.per_vertex_normals(V, shape.F)
    _, near = cKDTree(V).query(V[ids], neighbours + 1)
    near = near[:, 1:]

    def frames(points):
        n = N[points]
        helper = np.where(np.abs(n[:, :1]) < 0.9, [[1.0, 0, 0]], [[0, 1.0, 0]])
        u = np.cross(n, helper)
        u /= np.linalg.norm(u, axis=1, keepdims=True)
        return u, np.cross(n, u)

    u, w = frames(ids)
    X = V[near] - V[ids][:, None, :]
    X2 = np.stack([(X * u[:, None]).sum(2), (X * w[:, None]).sum(2)], axis=2)  # (s, k, 2)
    image = T[ids]
    u2, w2 = frames(image)
    Y = V[T[near]] - V[image][:, None, :]
    Y2 = np.stack([(Y * u2[:, None]).sum(2), (Y * w2[:, None]).sum(2)], axis=2)
    A = np.linalg.pinv(X2) @ Y2  # (s, 2, 2): X2 A ≈ Y2
    return bool(np.mean(np.linalg.det(A) < 0) > 0.5)


def composition_distances(probe: DiffusionProbe, maps: np.ndarray) -> np.ndarray:
    """``D[a, b, c]``: the ``probe`` distance of ``maps[a] ∘ maps[b]`` to ``maps[c]`` (the table is its argmin over c)."""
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


def consistent_elements(distances: np.ndarray, reverses: np.ndarray, confidence: np.ndarray) -> np.ndarray:
    """The elements kept so that their table is a group: least confident violators dropped one at a time.

    The table of the kept elements matches each composition to the nearest kept element
    (``distances``, from ``composition_distances``); a composition farther than ``NO_MATCH``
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
    >>> for a, b, c in [(0, 0, 0), (0, 1, 1), (1, 0, 1), (0, 2, 2), (2, 0, 2), (1, 1, 0), (2, 2, 0), (1, 2, 2), (2, 1, 2)]:
    ...     D[a, b, c] = 0.1
    >>> consistent_elements(D, np.array([False, False, True]), np.array([1.0, 0.94, 0.99])).tolist()
    [0, 2]
    """
    keep = np.arange(len(distances))
    while (counts := _violations(distances, reverses, keep)) is not None:
        counts[0] = 0
        candidates = np.flatnonzero(counts) if counts.any() else np.arange(1, len(keep))
        worst = np.lexsort((-counts[candidates], confidence[keep][candidates]))[0]
        keep = np.delete(keep, candidates[worst])
    for e in sorted(np.setdiff1d(np.arange(len(distances)), keep), key=lambda e: -confidence[e]):
        if e not in keep and (larger := generated(distances, np.append(keep, e))) is not None \
                and _violations(distances, reverses, larger) is None:
            keep = larger
    return np.sort(keep)


def generated(distances: np.ndarray, elements: np.ndarray) -> np.ndarray | None:
    """``elements`` and every product of them, matched among all (``distances``), until closed; None where a
    product is farther than ``NO_MATCH`` from every element.

    Examples
    --------
    >>> D = np.full((3, 3, 3), 1.0)
    >>> for a, b, c in [(0, 0, 0), (0, 1, 1), (1, 0, 1), (1, 1, 2), (0, 2, 2), (2, 0, 2), (2, 2, 1), (1, 2, 0), (2, 1, 0)]:
    ...     D[a, b, c] = 0.0  # C3: 1 ∘ 1 = 2
    >>> generated(D, np.array([0, 1])).tolist()
    [0, 1, 2]
    """
    group = np.unique(elements)
    while True:
        products = distances[np.ix_(group, group)]
        if (products.min(axis=2) > NO_MATCH).any():
            return None
        larger = np.union1d(group, products.argmin(axis=2))
        if len(larger) == len(group):
            return group
        group = larger


def _violations(distances: np.ndarray, reverses: np.ndarray, keep: np.ndarray) -> np.ndarray | None:
    """``group_violations`` of the table of the ``keep`` elements; None where it is a group table."""
    table, error = kept_table(distances, keep)
    counts = group_violations(table, reverses[keep], error > NO_MATCH)
    return None if not counts.any() and is_group_table(table) else counts


def kept_table(distances: np.ndarray, keep: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The multiplication table of the ``keep`` elements (each composition's nearest among them, as positions
    in ``keep``) and each composition's distance to that match."""
    among = distances[np.ix_(keep, keep, keep)]
    return among.argmin(axis=2), among.min(axis=2)


def _distortions(shape, maps: np.ndarray, area: float, sources: int, seed: int) -> tuple[np.ndarray, float]:
    """``isometric_distortions`` of each map and of a seeded random map, from ``sources`` seeded sources."""
    from ..shapes.geodesics import GeodesicDistances

    rng = np.random.default_rng(seed)
    n = shape.n_vertices
    chosen = rng.choice(n, size=min(sources, n), replace=False)
    targets = np.arange(n)
    geodesics = GeodesicDistances(shape)
    scale = np.sqrt(area)
    base = {int(x): geodesics.from_vertex(x) for x in chosen}

    def distortion(T):
        return float(np.mean([np.abs(base[int(x)] - geodesics.from_vertex(T[x])[T]).mean() for x in chosen]) / scale)

    return np.array([distortion(T) for T in maps]), distortion(rng.integers(0, n, n))


def acceptance_threshold(residuals: np.ndarray) -> float:
    """The largest eigenspace residual accepted, given those of the non-identity elements accepted so far.

    ``min(MAX_RESIDUAL, max(RESIDUAL_FLOOR, RESIDUAL_RATIO · min(residuals)))``: how well a map
    preserves the eigenspaces depends on how symmetric the tessellation is, so the bar is set by the
    best element found (rounding error on an exactly symmetric mesh).

    Examples
    --------
    >>> acceptance_threshold(np.array([])), acceptance_threshold(np.array([0.05, 0.3]))
    (0.3, 0.2)
    >>> acceptance_threshold(np.array([1e-13, 0.04]))
    1e-06
    """
    if len(residuals) == 0:
        return MAX_RESIDUAL
    return float(min(MAX_RESIDUAL, max(RESIDUAL_FLOOR, RESIDUAL_RATIO * residuals.min())))


def candidate_images(embedding: np.ndarray, graph, source: int) -> tuple[np.ndarray, np.ndarray, float]:
    """Local minima of SFD(``source``, ·) other than the source, by increasing SFD, split into those below and
    above the largest ratio gap between them (``gisif.symmetry.orbits.orbit_threshold``, the source left out: on a
    tessellation that is not symmetric the jump from the source's own 0 would dominate).

    Returns ``below, above, gap``: ``len(below) + 1`` estimates the source's orbit size and ``gap`` (the
    ratio of the first SFD above to the last below, ≥ 1) how clearly the orbit stands out.

    Examples
    --------
    >>> from gisif.synthetic import star
    >>> from gisif.analysis.pipeline import analyze
    >>> s = star(2)
    >>> tip = int(np.argmax(s.shape.V[:, 0]))
    >>> below, above, gap = candidate_images(analyze(s.shape, k=60).sfe, neighbourhood_graph(s.shape), tip)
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
    inside = distance[minima] <= orbit_threshold(distance[minima][:ORBIT_CANDIDATES], noise)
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


def polished_mirrors(analysis, maps: np.ndarray, residuals: np.ndarray, reverses: np.ndarray, probe: DiffusionProbe,
                     bar: float, refine_k: int = REFINE_K, cache=None, orientation_ids: np.ndarray | None = None,
                     progress: Callable[[str], None] | None = None, spectrum: Spectrum | None = None
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The group's orientation-reversing involutions refined as ``gisif mirror`` refines its map.

    Each element that reverses the orientation, is an involution (``maps[e] ∘ maps[e]`` within
    ``SAME_ELEMENT`` of the identity) and is not exact (residual above ``RESIDUAL_FLOOR``: an exact map
    cannot be improved) is refined by ``gisif.symmetry.mirror.refine_mirror`` on ``spectrum`` (by default
    ``refine_k`` eigenpairs, ``refinement_spectrum`` through ``cache``). The refined map replaces the
    element where it is still nearest to it (``probe``, within ``SAME_ELEMENT``), still reverses the
    orientation and its eigenspace
    residual on the analysis's spectrum is at most ``bar``: the group's mirror of a nearly bilateral shape
    is then ``gisif mirror``'s. Neither the eigenspace residual nor the geodesic distortion ranks the two
    maps reliably (FAUST 000: residual 0.229 for the group's map with hit rate 0.932, 0.249 for the refined
    one with 0.955; keeping the less distorted of the two, from 40 seeded sources, kept FAUST 060's map at
    0.946 against the refined 0.962), so the refined map is kept whenever it passes
    (docs/experiments/symmetries.md).

    Returns
    -------
    maps, residuals : copies with the polished elements replaced
    polished : (g,) bool array, which elements were replaced

    Examples
    --------
    >>> from gisif.synthetic import creature
    >>> from gisif.analysis.pipeline import analyze
    >>> c = creature(1)
    >>> a = analyze(c.shape, k=40)
    >>> maps = np.array(c.perms)
    >>> _, _, polished = polished_mirrors(a, maps, np.array([0.0, 1e-14]), np.array([False, True]),
    ...                                   DiffusionProbe(a.spectrum), 1e-6)
    >>> polished.tolist()  # the exact mirror is kept as it is
    [False, False]
    """
    report = progress or (lambda stage: None)
    shape, n = analysis.shape, analysis.shape.n_vertices
    ids = sample_vertices(analysis.spectrum.mass, 1000, 0) if orientation_ids is None else orientation_ids
    maps, residuals = maps.copy(), residuals.astype(float).copy()
    polished = np.zeros(len(maps), dtype=bool)
    identity = np.arange(n)
    for e in range(1, len(maps)):
        T = maps[e]
        if not reverses[e] or residuals[e] <= RESIDUAL_FLOOR or probe.distance(compose(T, T), identity) > SAME_ELEMENT:
            continue
        if spectrum is None:
            report(f"spectrum for the mirror refinement (k = {refine_k})")
            spectrum = refinement_spectrum(analysis, refine_k, cache)
        report(f"mirror refinement of element {e}")
        P = refine_mirror(analysis, spectrum, T)
        distances = probe.distances(P, maps)
        if int(np.argmin(distances)) != e or distances[e] > SAME_ELEMENT or not orientation_reverses(shape, P, ids):
            continue
        residual = eigenspace_residual(analysis.spectrum, analysis.groups, P)
        if residual <= bar:
            maps[e], residuals[e], polished[e] = P, residual, True
    return maps, residuals, polished


def symmetries(analysis, max_order: int = MAX_ORDER, seed: int = 0, sources: int = 10,
               progress: Callable[[str], None] | None = None, refine_k: int = REFINE_K,
               cache=None) -> Symmetries:
    """Every intrinsic symmetry of an analyzed mesh, the group table and the group's name.

    Parameters
    ----------
    analysis : gisif.Analysis
        Of a triangle mesh (the orientation test needs faces).
    max_order : int
        Stop after this many elements (``MAX_ORDER``).
    seed : int
        Seeds the anchor candidates and the distortion sources.
    sources : int
        Geodesic sources of the distortion score.
    progress : callable, optional
        Called with the name of each stage as it starts.
    refine_k : int
        Eigenpairs of the mirror refinement of reversing involutions (``polished_mirrors``; ``REFINE_K``,
        as ``gisif mirror``); more than the analysis has costs one more solve, through ``cache`` when given.
    cache : gisif.spectral.cache.SpectrumCache, optional

    Returns
    -------
    Symmetries

    Raises
    ------
    ParameterError
        If ``analysis`` is of a point cloud, ``max_order`` < 1 or ``refine_k`` is too small.

    Examples
    --------
    >>> from gisif.synthetic import rounded_box
    >>> from gisif.analysis.pipeline import analyze
    >>> b = rounded_box(2)
    >>> found = symmetries(analyze(b.shape, k=40))
    >>> found.order, found.name
    (8, 'D2h')
    """
    shape, spectrum, groups = analysis.shape, analysis.spectrum, analysis.groups
    if shape.F is None:
        raise ParameterError("analysis: symmetries needs a triangle mesh (orientation is tested on faces)")
    if max_order < 1:
        raise ParameterError(f"max_order must be >= 1, got {max_order}")
    check_refine_k(refine_k)
    report = progress or (lambda stage: None)
    V, area, n = shape.V, spectrum.area, shape.n_vertices
    K = int(groups[-1, 1])
    times = np.array(HEAT_TIMES) * area
    ids = sample_vertices(spectrum.mass, REFINE_SAMPLE, seed)
    probe = DiffusionProbe(spectrum, seed=seed)

    report("anchor")
    graph = neighbourhood_graph(shape)
    chosen = sample_vertices(spectrum.mass, ANCHOR_CANDIDATES, seed)
    scored = [(anchor_score(below, gap), int(x), below, above)
              for x in chosen for below, above, gap in [candidate_images(analysis.sfe, graph, int(x))]]
    scored.sort(key=lambda row: -row[0])
    anchors = [(anchor, np.concatenate([below, above])[:max(max_order, MAX_MISSES)])
               for _, anchor, below, above in scored[:ANCHORS]]

    found: list[tuple[np.ndarray, np.ndarray, float]] = [(np.arange(n), np.eye(K), 0.0)]  # the identity, exactly

    dominant: list[np.ndarray] = []  # gisif mirror's map where accepted by its own test: exempt from the bar

    def threshold() -> float:
        return acceptance_threshold(np.array([r for T, _, r in found[1:] if not any(T is d for d in dominant)]))

    def prune() -> None:  # a better element lowers the bar
        found[1:] = [element for element in found[1:] if element[2] <= threshold()
                     or any(element[0] is d for d in dominant)]

    def known(T) -> bool:
        return probe.distances(T, np.array([other for other, _, _ in found])).min() <= SAME_ELEMENT

    def consider(T0, start=None) -> bool:
        """Refine and verify a candidate map; True when it is a new symmetry (a known one is a miss)."""
        exact = threshold() <= RESIDUAL_FLOOR  # an exactly symmetric mesh: a good start converges at once
        for begin in ([start] if start is not None or exact else [None, REFINE_COARSE]):
            T, C = refine_symmetry(spectrum, groups, T0, ids, begin)
            residual = eigenspace_residual(spectrum, groups, T)
            if residual <= threshold():
                break
        else:
            return False
        if known(T):
            return False
        found.append((T, C, residual))
        prune()
        return True

    def close() -> None:
        done = 0
        while done < len(found) and len(found) < max_order:
            a = 0
            while a < len(found) and done < len(found) and len(found) < max_order:  # found may shrink
                product = compose(found[a][0], found[done][0])
                if not known(product):
                    consider(product, start=K)  # already close: no coarse retry
                a += 1
            done += 1

    for anchor, images in anchors:  # a second anchor: its stabilizer may differ (no vertex of a coarse mesh is generic)
        report(f"candidates ({len(images)} SFD minima of vertex {anchor})")
        misses = 0
        for y in images:
            if len(found) >= max_order or misses >= MAX_MISSES:
                break
            if any(T[anchor] == y for T, _, _ in found):
                continue  # a known element already sends the anchor there
            if consider(initial_map(spectrum, K, analysis.sfe, anchor, int(y), times)):
                misses = 0
                close()
            else:
                misses += 1

    refinement, refined = None, []  # refined: elements that already are gisif mirror's map (not polished again)
    exact = threshold() <= RESIDUAL_FLOOR  # an exactly symmetric mesh: the anchors' maps converged at once
    if len(found) < max_order and not exact:  # a dominant reflection (gisif mirror's map), where they do not converge
        report(f"mirror candidate (spectrum k = {refine_k})")
        refinement = refinement_spectrum(analysis, refine_k, cache)
        M = refine_mirror(analysis, refinement, sfd_self_map(analysis.sfe, V, EXCLUDE * np.sqrt(area)))
        residual = eigenspace_residual(spectrum, groups, M)
        distances = probe.distances(M, np.array([other for other, _, _ in found]))
        e = int(np.argmin(distances))
        if distances[e] <= SAME_ELEMENT:
            if e > 0 and residual < found[e][2]:  # a better map of a known element (TOSCA wolf1: 0.046 vs 0.222)
                found[e] = (M, symmetry_functional_map(spectrum, groups, M, K), residual)
                refined.append(M)
                prune()
        else:
            alone = len(found) == 1 and map_report(M, shape, spectrum.mass)["accepted"]
            if residual <= threshold() or alone:
                found.append((M, symmetry_functional_map(spectrum, groups, M, K), residual))
                dominant.extend([M] if residual > threshold() else [])
                refined.append(M)
                prune()
            else:
                consider(M, start=K)
    close()  # again: elements dropped by a lowered bar may have hidden products
    maps = np.array([T for T, _, _ in found])
    residuals = np.array([r for _, _, r in found])
    functional_maps = np.array([C for _, C, _ in found])
    orientation_ids = ids[:: max(1, len(ids) // 1000)]
    reverses = np.array([orientation_reverses(shape, T, orientation_ids) for T in maps])
    as_mirror = np.array([any(T is M for M in refined) for T, _, _ in found])
    maps, residuals, polished = polished_mirrors(analysis, maps, residuals, reverses & ~as_mirror, probe, threshold(),
                                                 refine_k, cache, orientation_ids, report, refinement)
    for e in np.flatnonzero(polished):
        functional_maps[e] = symmetry_functional_map(spectrum, groups, maps[e], K)
    report("distortion")
    distortion, random = _distortions(shape, maps, area, sources, seed)
    confidence = np.clip((random - distortion) / max(random - distortion[0], 1e-300), 0.0, 1.0)
    report("group table")
    distances = composition_distances(probe, maps)
    truncated = len(maps) >= max_order  # a partial list, as asked: kept whole
    keep = np.arange(len(maps)) if truncated else consistent_elements(distances, reverses, confidence)
    dropped_residuals = np.delete(residuals, keep)
    maps, functional_maps, residuals, reverses, distortion, confidence, polished = (
        x[keep] for x in (maps, functional_maps, residuals, reverses, distortion, confidence, polished))
    table, error = kept_table(distances, keep)
    orders = element_orders(table)
    edge = np.linalg.norm(V[shape.F[:, 0]] - V[shape.F[:, 1]], axis=1).mean()
    fixed = np.array([int((np.linalg.norm(V[T] - V, axis=1) <= 0.5 * edge).sum()) for T in maps])
    name = point_group_name(table, reverses, fixed > 0)
    params = {"anchors": [a for a, _ in anchors], "candidates": [int(len(i)) for _, i in anchors], "max_order": max_order, "seed": seed,
              "basis": K, "verify_k": VERIFY_K, "accepted_residual": threshold(), "heat_times": list(HEAT_TIMES),
              "distortion_sources": sources, "random_map_distortion": random, "refine_k": refine_k,
              "polished": np.flatnonzero(polished).tolist(),
              "dropped_residuals": [float(r) for r in dropped_residuals], "group_checked": not truncated}
    return Symmetries(maps, functional_maps, orders, reverses, fixed, residuals, distortion, confidence, table,
                      float(error.max()), name, params)
