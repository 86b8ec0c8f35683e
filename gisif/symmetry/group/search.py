"""The search for a shape's symmetry maps: candidate maps refined, verified and kept when new.

``GroupSearch`` holds the elements found so far (``Element`` records, the identity first)
and the rules that decide about a candidate: refined by block-orthogonal ZoomOut
(``refine_element``), accepted when its eigenspace residual is within the bar the best
element sets (``acceptance_threshold``), new when no known element sends a vertex sample
near where it does (``DiffusionProbe``), and composed with the others until the set is
closed. ``gisif.symmetry.group.pipeline`` drives it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...invariants.selfmap import sample_vertices
from ..maps.fmaps import block_orthogonal, symmetry_functional_map
from ..inputs import SymmetryInput
from ..params import GroupParams
from ..maps.measures import DiffusionProbe, eigenspace_residual
from ..maps.pointmaps import point_map
from ..maps.zoomout import full_map, growing_schedule, zoomout
from .table import compose


@dataclass(frozen=True, eq=False)
class Element:
    """One symmetry map found.

    Attributes
    ----------
    map : (n,) int array, the vertex each vertex goes to
    fmap : (K, K) float array, its block-orthogonal functional map on the groups' basis
    residual : float, its eigenspace residual (``gisif.symmetry.maps.measures.eigenspace_residual``)
    origin : str, how it was found: ``"identity"``, ``"anchor"``, ``"closure"``, ``"mirror"``
        (``gisif mirror``'s map) or ``"polished"`` (refined as ``gisif mirror`` refines)
    exempt : bool, accepted by the mirror test although above the residual bar (it then sets no bar)
    """

    map: np.ndarray
    fmap: np.ndarray
    residual: float
    origin: str
    exempt: bool = False


def acceptance_threshold(residuals: np.ndarray, params: GroupParams) -> float:
    """The largest eigenspace residual accepted, given those of the non-identity elements accepted so far.

    ``min(max_residual, max(residual_floor, residual_ratio · min(residuals)))``: how well a map preserves the
    eigenspaces depends on how symmetric the tessellation is, so the bar is set by the best element found
    (rounding error on an exactly symmetric mesh).

    Examples
    --------
    >>> p = GroupParams()
    >>> acceptance_threshold(np.array([]), p), acceptance_threshold(np.array([0.05, 0.3]), p)
    (0.3, 0.2)
    >>> acceptance_threshold(np.array([1e-13, 0.04]), p)
    1e-06
    """
    if len(residuals) == 0:
        return params.max_residual
    return float(min(params.max_residual, max(params.residual_floor, params.residual_ratio * residuals.min())))


def refine_element(x: SymmetryInput, T: np.ndarray, ids: np.ndarray, params: GroupParams, start: int | None = None,
                   workers: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """ZoomOut with block-orthogonal functional maps (``block_orthogonal``, blocks along the groups up to
    ``verify_k``) on the groups' whole basis, or from ``start`` eigenfunctions growing by ``search_growth`` at
    group boundaries; ``search_final`` iterations on the whole basis, stopping once the sample's images stay.

    Returns the map with the sample ``ids``'s images refined and the last functional map (``full_map`` maps
    every vertex from it).
    """
    K, groups = x.basis, x.groups
    sizes = growing_schedule(K if start is None else start, K, params.search_growth, groups[:, 1])
    sizes += [K] * (params.search_final - 1)
    return zoomout(x.spectrum, T, sizes, lambda C: block_orthogonal(C, groups, params.verify_k), ids, workers,
                  until_fixed=True)


class GroupSearch:
    """The elements found so far and the rules a candidate map is judged by.

    Parameters
    ----------
    x : SymmetryInput
    params : GroupParams
    workers : int
        Threads of the nearest-neighbour queries.

    Examples
    --------
    >>> import gisif
    >>> from gisif.synthetic import creature
    >>> c = creature(1)
    >>> search = GroupSearch(gisif.analyze(c.shape, k=30).symmetry_input(30), GroupParams())
    >>> search.consider(c.perms[1], "anchor"), search.consider(c.perms[1], "anchor"), len(search.elements)
    (True, False, 2)
    """

    def __init__(self, x: SymmetryInput, params: GroupParams, workers: int = 1):
        self.x, self.params, self.workers = x, params, workers
        self.ids = sample_vertices(x.spectrum.mass, params.search_sample, params.seed)
        probe_ids = self.ids[np.linspace(0, len(self.ids) - 1, min(params.probe_sample, len(self.ids))).astype(int)]
        self.probe = DiffusionProbe(x.eigenpairs(x.basis), params.probe_time, ids=probe_ids)  # within the sample
        self.elements = [Element(np.arange(x.n), np.eye(x.basis), 0.0, "identity")]

    @property
    def maps(self) -> np.ndarray:
        """(g, n) the elements' vertex maps."""
        return np.array([e.map for e in self.elements])

    def threshold(self) -> float:
        """The residual bar (``acceptance_threshold`` of the non-identity elements that set one)."""
        residuals = np.array([e.residual for e in self.elements[1:] if not e.exempt])
        return acceptance_threshold(residuals, self.params)

    @property
    def exact(self) -> bool:
        """Whether an exact element was found (the bar is at rounding error: an exactly symmetric mesh)."""
        return self.threshold() <= self.params.residual_floor

    def residual(self, T: np.ndarray, ids: np.ndarray | None = None) -> float:
        """``eigenspace_residual`` of ``T`` on the groups' basis (over the vertices ``ids`` when given)."""
        return eigenspace_residual(self.x.spectrum, self.x.groups, T, self.params.verify_k, ids)

    def nearest(self, T: np.ndarray) -> tuple[int, float]:
        """The known element nearest to ``T`` and its ``DiffusionProbe`` distance."""
        distances = self.probe.distances(T, self.maps)
        e = int(np.argmin(distances))
        return e, float(distances[e])

    def known(self, T: np.ndarray) -> bool:
        """Whether ``T`` is within ``same_element`` of a known element."""
        return self.nearest(T)[1] <= self.params.same_element

    def add(self, element: Element, index: int | None = None) -> None:
        """Keep ``element`` (in place of element ``index`` when given), then drop the elements above the bar
        (a better element lowers it)."""
        if index is None:
            self.elements.append(element)
        else:
            self.elements[index] = element
        bar = self.threshold()
        self.elements[1:] = [e for e in self.elements[1:] if e.residual <= bar or e.exempt]

    def consider(self, T0: np.ndarray, origin: str, start: int | None = None) -> bool:
        """Refine and verify a candidate map; True when it is a new symmetry (a known one is a miss).

        Refined on the whole basis, and again from ``search_coarse`` eigenfunctions upwards when that fails on
        a mesh that is not exactly symmetric (an exact mesh's good starts converge at once), unless ``start``
        says where to begin. The residual bar and the known elements are checked on the refinement's sample
        first (its images among all vertices; it holds the probe's vertices); only a new element is mapped on
        every vertex and checked again.
        """
        starts = [start] if start is not None or self.exact else [None, self.params.search_coarse]
        for begin in starts:
            T, C = refine_element(self.x, T0, self.ids, self.params, begin, self.workers)
            T[self.ids] = point_map(self.x.spectrum, C, self.ids, workers=self.workers)  # images among all vertices
            whole = self.exact and self.residual(T, self.ids) > self.threshold()  # polished: every vertex mapped
            if whole:
                T, C = self.polished(full_map(self.x.spectrum, C, self.workers))
            if self.residual(T, self.ids) <= self.threshold():
                break
        else:
            return False
        if self.known(T):
            return False
        if not whole:
            T = full_map(self.x.spectrum, C, self.workers)
        residual = self.residual(T)
        if residual > self.threshold() or self.known(T):
            return False
        fmap = symmetry_functional_map(self.x.spectrum, self.x.groups, T, self.x.basis, self.params.verify_k)
        self.add(Element(T, fmap, residual, origin))
        return True

    def polished(self, T: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``T`` refined on every vertex on the whole basis (``search_final`` iterations at most, stopping once
        no image changes) and the last functional map.

        Used once an exact element is known: the sample's fit leaves the images about a vertex spacing off
        on a fine mesh, far above the rounding-error bar that element sets, so every later candidate would
        fail it (the exact star at 3602 vertices came out C2v without this).
        """
        return refine_element(self.x, T, np.arange(self.x.n), self.params, self.x.basis, self.workers)

    def close(self) -> None:
        """Compose the elements with each other; products that match none are candidates, until closed."""
        done = 0
        while done < len(self.elements) < self.params.max_order:
            a = 0
            while a < len(self.elements) and done < len(self.elements) < self.params.max_order:  # may shrink
                product = compose(self.elements[a].map, self.elements[done].map)
                if not self.known(product):
                    self.consider(product, "closure", start=self.x.basis)  # already close: no coarse retry
                a += 1
            done += 1
