"""The group search's result: the elements kept (a consistent group unless the search stopped at ``max_order``),
their orientation, fixed points, distortion, confidence, table and name (``group_of``), and its npz form
(``Symmetries.as_arrays``: ``gisif symmetries`` writes it) and JSON form (``Symmetries.to_json``)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ...files import to_json
from ...shapes.shape import compact_repr
from ..maps.measures import GeodesicDistortion, confidence, fixed_vertices, half_edge, map_orientation
from .names import element_orders, point_group_name
from ..inputs import SymmetryContext
from .search import GroupSearch
from .table import composition_distances, consistent_elements, kept_table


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
    residual : (g,) float array, the eigenspace residual (``gisif.symmetry.maps.measures.eigenspace_residual``)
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
        return {"maps": self.maps, "functional_maps": self.functional_maps, "orders": self.orders,
                "reverses": self.reverses, "fixed_points": self.fixed_points, "residual": self.residual,
                "distortion": self.distortion, "confidence": self.confidence, "table": self.table,
                "closure_error": np.float64(self.closure_error), "name": np.str_(self.name),
                "params": np.str_(to_json(self.params))}

    def to_json(self) -> dict:
        """The JSON form (``gisif symmetries --json``): the order, the group's name, the closure error and how many
        maps were dropped."""
        return {"order": int(self.order), "name": self.name, "closure_error": float(self.closure_error),
                "dropped": len(self.params["dropped_residuals"])}


def group_of(search: GroupSearch, anchors: list, context: SymmetryContext, record: dict) -> Symmetries:
    """The elements found, reduced to a consistent group (unless the search stopped at ``max_order``), with
    their orientation, fixed points, distortion, confidence, table and name; ``record`` (the parameters) goes into
    ``Symmetries.params`` with what the search decided."""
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
    record = {**record, "anchors": [a for a, _ in anchors], "candidates": [int(len(i)) for _, i in anchors],
              "basis": x.basis, "accepted_residual": search.threshold(), "random_map_distortion": measure.random_map(),
              "origins": [search.elements[e].origin for e in keep],
              "dropped_residuals": [float(search.elements[e].residual)
                                    for e in np.setdiff1d(np.arange(len(maps)), keep)],
              "group_checked": not truncated}
    return Symmetries(maps[keep], np.array([search.elements[e].fmap for e in keep]), element_orders(table),
                      reverses[keep], fixed, np.array([search.elements[e].residual for e in keep]), distortion[keep],
                      trust[keep], table, float(error.max()), point_group_name(table, reverses[keep], fixed > 0),
                      record)
