"""Every intrinsic symmetry of a shape as a vertex map and a functional map, and the group they form.

An intrinsic symmetry ``g`` maps every eigenspace of the Laplace–Beltrami operator onto
itself by an orthogonal transformation, so its functional map is block diagonal along the
(certified complete) eigenvalue groups with orthogonal blocks. ``symmetries`` runs:

1. anchors (``gisif.symmetry.anchors``): vertices with large SFD orbits, whose orbit points
   are candidate images, each giving an initial map;
2. the search (``gisif.symmetry.search.GroupSearch``): each candidate refined by block-orthogonal
   ZoomOut, accepted within the residual bar set by the best element, kept when new, composed
   with the others until closed;
3. unless an exact element was found (an exactly symmetric mesh, whose candidates converge at
   once), ``gisif mirror``'s map as one more candidate (``offer_mirror``): on a nearly bilateral
   shape the anchors' maps do not always converge to the mirror, this one does;
4. the polish: every orientation-reversing involution that is not exact refined as ``gisif mirror``
   refines (``polish``);
5. the group: the table matches each composition to the nearest element; while it is not a
   group table, the least confident element taking part is dropped (``gisif.symmetry.table``);
   ``gisif.symmetry.group_names`` names it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ..errors import ParameterError
from ..shapes.shape import compact_repr
from .anchors import choose_anchors, initial_map
from .fmaps import symmetry_functional_map
from .group_names import element_orders, point_group_name
from .inputs import SymmetryContext, SymmetryInput, SymmetryParams, as_input, settings
from .metrics import GeodesicDistortion, confidence, fixed_vertices, half_edge, map_orientation
from .mirror import MirrorMaps, mirror_maps, refine_mirror
from .search import Element, GroupSearch
from .table import compose, composition_distances, consistent_elements, kept_table


@dataclass(frozen=True, eq=False, repr=False)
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
    residual : (g,) float array, the eigenspace residual (``gisif.symmetry.metrics.eigenspace_residual``)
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


def search_anchors(search: GroupSearch, anchors: list[tuple[int, np.ndarray]], context: SymmetryContext) -> None:
    """Try each anchor's candidate images in turn (skipping those a known element already sends it to) until
    ``max_misses`` in a row give no new element or ``max_order`` elements are found; close after each new one."""
    params, x = search.params, search.x
    times = np.array(params.heat_times) * x.area
    for anchor, images in anchors:  # a second anchor: its stabilizer may differ (no vertex of a coarse mesh is generic)
        context.report(f"candidates ({len(images)} SFD minima of vertex {anchor})")
        misses = 0
        for y in images:
            if len(search.elements) >= params.max_order or misses >= params.max_misses:
                break
            if any(e.map[anchor] == y for e in search.elements):
                continue  # a known element already sends the anchor there
            if search.consider(initial_map(x, anchor, int(y), times, search.workers), "anchor"):
                misses = 0
                search.close()
            else:
                misses += 1


def offer_mirror(search: GroupSearch, M: np.ndarray, accepted: bool) -> None:
    """``gisif mirror``'s map ``M`` as a candidate: it replaces the known element it matches where its residual
    is lower; a new one is kept within the bar, or above it where nothing but the identity was found and
    ``gisif mirror`` ``accepted`` it (true mirrors of bent shapes have residuals above any bar that rejects
    wrong elements of remeshed ones); otherwise it is refined like the others."""
    x, params = search.x, search.params
    residual = search.residual(M)
    element = Element(M, symmetry_functional_map(x.spectrum, x.groups, M, x.basis, params.verify_k), residual, "mirror")
    e, distance = search.nearest(M)
    if distance <= params.same_element:
        if e > 0 and residual < search.elements[e].residual:  # a better map of a known element
            search.add(element, index=e)
    elif residual <= search.threshold() or (len(search.elements) == 1 and accepted):
        search.add(Element(element.map, element.fmap, residual, "mirror", exempt=residual > search.threshold()))
    else:
        search.consider(M, "closure", start=x.basis)


def polish(search: GroupSearch, refinable, context: SymmetryContext) -> None:
    """Refine every orientation-reversing involution that is not exact (nor already ``gisif mirror``'s map) as
    ``gisif mirror`` refines (``refine_mirror``); the result replaces the element where it is still nearest to
    it (within ``same_element``), still reverses the orientation and passes the residual bar. ``refinable()``
    gives the input with ``refine_k`` eigenpairs (asked for only when there is an element to polish)."""
    x, params = search.x, search.params
    bar = search.threshold()
    identity = np.arange(x.n)
    for e, element in enumerate(list(search.elements)):
        T = element.map
        if e == 0 or element.origin == "mirror" or element.residual <= params.residual_floor \
                or map_orientation(T, x.shape.V, x.shape.F) >= 0 \
                or search.probe.distance(compose(T, T), identity) > params.same_element:
            continue
        context.report(f"mirror refinement of element {e}")
        P = refine_mirror(refinable(), T, params, context)
        nearest, distance = search.nearest(P)
        residual = search.residual(P)
        if nearest == e and distance <= params.same_element and residual <= bar \
                and map_orientation(P, x.shape.V, x.shape.F) < 0:
            fmap = symmetry_functional_map(x.spectrum, x.groups, P, x.basis, params.verify_k)
            search.elements[e] = Element(P, fmap, residual, "polished")


def symmetries(x: SymmetryInput, params: SymmetryParams | None = None, context: SymmetryContext | None = None,
               mirror: Callable[[], MirrorMaps] | None = None) -> Symmetries:
    """Every intrinsic symmetry of a mesh, the group table and the group's name.

    Parameters
    ----------
    x : SymmetryInput or gisif.Analysis
        Of a triangle mesh (the orientation test needs faces); ``gisif.Analysis.symmetry_input`` makes one
        (an analysis given here makes its own: ``as_input``).
    params : SymmetryParams, optional
        ``max_order`` stops the search after that many elements; ``seed`` seeds the anchors, probes and
        distortion sources; ``refine_k`` the eigenpairs of the mirror refinement.
    context : SymmetryContext, optional
        Progress (the name of each stage as it starts) and threads.
    mirror : callable, optional
        Gives ``gisif mirror``'s maps of ``x`` when the search needs them (``mirror_maps`` by default; an
        analysis passes its own, computed once).

    Returns
    -------
    Symmetries

    Raises
    ------
    ParameterError
        If ``x`` is of a point cloud.

    Examples
    --------
    >>> import gisif
    >>> from gisif.synthetic import rounded_box
    >>> found = symmetries(gisif.analyze(rounded_box(2).shape, k=40).symmetry_input(40))
    >>> found.order, found.name
    (8, 'D2h')
    """
    params, context = settings(params, context)
    given, x = x, as_input(x, 1)  # the search needs the groups' eigenpairs; more are solved only when needed

    def refinable() -> SymmetryInput:
        return as_input(given, params.refine_k)

    if x.shape.F is None:
        raise ParameterError("symmetries needs a triangle mesh (orientation is tested on faces); "
                             "this shape is a point cloud", arguments=("x",))
    search = GroupSearch(x, params, context.threads())
    context.report("anchor")
    anchors = choose_anchors(x, params)
    search_anchors(search, anchors, context)
    if len(search.elements) < params.max_order and not search.exact:  # a dominant reflection, where they miss it
        context.report(f"mirror candidate (k = {params.refine_k})")
        found = mirror() if mirror is not None else mirror_maps(refinable(), params, context)
        offer_mirror(search, found.refined, found.reports["refined"].accepted)
    search.close()  # again: elements dropped by a lowered bar may have hidden products
    polish(search, refinable, context)
    return group_of(search, anchors, context)


def group_of(search: GroupSearch, anchors: list, context: SymmetryContext) -> Symmetries:
    """The elements found, reduced to a consistent group (unless the search stopped at ``max_order``), with
    their orientation, fixed points, distortion, confidence, table and name."""
    x, params = search.x, search.params
    V = x.shape.V
    maps = search.maps
    reverses = np.array([map_orientation(T, V, x.shape.F) < 0 for T in maps])
    context.report("distortion")
    measure = GeodesicDistortion.sampled(x.geodesics, x.spectrum.mass, params.sources, x.n, params.seed)
    distortion = np.array([measure(T) for T in maps])
    trust = confidence(distortion, measure.random_map())
    context.report("group table")
    distances = composition_distances(search.probe, maps)
    truncated = len(maps) >= params.max_order  # a partial list, as asked: kept whole
    keep = np.arange(len(maps)) if truncated else consistent_elements(distances, reverses, trust,
                                                                     2 * params.same_element)
    table, error = kept_table(distances, keep)
    fixed = np.array([len(fixed_vertices(maps[e], V, half_edge(x.shape))) for e in keep])
    record = {**params.to_json(), "anchors": [a for a, _ in anchors], "candidates": [int(len(i)) for _, i in anchors],
              "basis": x.basis, "accepted_residual": search.threshold(), "random_map_distortion": measure.random_map(),
              "origins": [search.elements[e].origin for e in keep],
              "dropped_residuals": [float(search.elements[e].residual)
                                    for e in np.setdiff1d(np.arange(len(maps)), keep)],
              "group_checked": not truncated}
    return Symmetries(maps[keep], np.array([search.elements[e].fmap for e in keep]), element_orders(table),
                      reverses[keep], fixed, np.array([search.elements[e].residual for e in keep]), distortion[keep],
                      trust[keep], table, float(error.max()), point_group_name(table, reverses[keep], fixed > 0),
                      record)
