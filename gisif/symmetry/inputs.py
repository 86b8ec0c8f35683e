"""What the symmetry tools take: the shape's spectral data (``SymmetryInput``), their parameters
(``SymmetryParams``) and how they run (``SymmetryContext``).

``SymmetryInput`` is a frozen value of the lower layers (shape, certified spectrum, eigenvalue
groups, SFE, operator settings): ``gisif.Analysis.symmetry_input`` makes one from an analysis, so
nothing in ``gisif.symmetry`` depends on the analysis layer, and the spectrum it holds already has
the eigenpairs the refinements use (one solve per command). Its precomputations (the neighbourhood
graph, the geodesic distance solver) are built once, when first asked for.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..checks import instance, integer, number, replaced
from ..errors import ParameterError
from ..shapes.shape import Shape
from ..spectral.spectrum import Spectrum


@dataclass(frozen=True, eq=False, repr=False)
class SymmetryInput:
    """A shape's spectral data, as the symmetry tools use it.

    Attributes
    ----------
    shape : Shape
    spectrum : Spectrum
        Certified eigenpairs, at least as many as the groups cover; the refinements use up to
        ``SymmetryParams.refine_k`` of them (fewer where it has fewer).
    groups : (g, 2) int array
        Complete groups of repeated eigenvalues (half-open ranges) of the first eigenpairs.
    sfe : (n, m) float array
        The symmetry-factored embedding.
    operator, mass : str
        The Laplace–Beltrami operator and lumped mass the spectrum is of.

    Examples
    --------
    >>> import gisif
    >>> from gisif.synthetic import creature
    >>> x = gisif.analyze(creature(1).shape, k=20, solve_k=40).symmetry_input(40)
    >>> x.spectrum.k, x.basis, x.n
    (40, 20, 338)
    """

    shape: Shape
    spectrum: Spectrum
    groups: np.ndarray
    sfe: np.ndarray
    operator: str = "cotangent"
    mass: str = "voronoi"

    def __post_init__(self):
        n = self.shape.n_vertices
        if self.spectrum.eigenvectors.shape[0] != n or self.sfe.shape[0] != n:
            raise ParameterError(f"spectrum ({self.spectrum.eigenvectors.shape[0]} rows) and sfe "
                                 f"({self.sfe.shape[0]} rows) must have one row per vertex ({n})",
                                 arguments=("spectrum", "sfe"))
        if len(self.groups) == 0 or int(self.groups[-1, 1]) > self.spectrum.k:
            raise ParameterError(f"groups must be non-empty ranges within the spectrum's {self.spectrum.k} "
                                 "eigenpairs", arguments=("groups",))

    def __repr__(self) -> str:
        return (f"<SymmetryInput of {self.shape.name}: {self.n} vertices, {self.spectrum.k} eigenpairs, "
                f"{len(self.groups)} groups>")

    @property
    def n(self) -> int:
        """Number of vertices."""
        return self.shape.n_vertices

    @property
    def basis(self) -> int:
        """Eigenfunctions the groups cover (the analysis's basis)."""
        return int(self.groups[-1, 1])

    @property
    def area(self) -> float:
        """Total area."""
        return self.spectrum.area

    @property
    def scale(self) -> float:
        """√area, the unit of lengths."""
        return float(np.sqrt(self.spectrum.area))

    def eigenpairs(self, k: int) -> Spectrum:
        """The first ``k`` eigenpairs (all of them where the spectrum has fewer)."""
        return self.spectrum.head(min(k, self.spectrum.k))

    @cached_property
    def graph(self):
        """Vertex adjacency (``gisif.symmetry.orbits.neighbourhood_graph``), built once."""
        from .orbits import neighbourhood_graph

        return neighbourhood_graph(self.shape)

    @cached_property
    def geodesics(self):
        """The prefactored heat-method distances (``gisif.shapes.geodesics.GeodesicDistances``), built once."""
        from ..shapes.geodesics import GeodesicDistances

        return GeodesicDistances(self.shape)


@dataclass(frozen=True)
class SymmetryContext:
    """How the symmetry tools run: ``progress`` is called with the name of each stage as it starts;
    ``workers`` is the thread count of the nearest-neighbour queries (None: ``gisif.threads.budget()``,
    the idle cores). Neither changes a result.

    Examples
    --------
    >>> stages = []
    >>> SymmetryContext(progress=stages.append).report("refinement")
    >>> stages
    ['refinement']
    """

    progress: Callable[[str], None] | None = None
    workers: int | None = None

    def report(self, stage: str) -> None:
        """Tell ``progress`` that ``stage`` starts."""
        if self.progress is not None:
            self.progress(stage)

    def threads(self) -> int:
        """Threads for a nearest-neighbour query."""
        from ..threads import budget

        return self.workers or budget()


@dataclass(frozen=True)
class SymmetryParams:
    """The parameters of mirror maps and of the symmetry group search (one frozen value, like ``Params``).

    Which shapes each default was chosen on is in docs/experiments/symmetry_generalization.md (mirror maps:
    one half of the 45 shared FAUST/TOSCA shapes, checked on the other) and symmetries.md (the search).

    Parameters
    ----------
    refine_k : int
        Eigenpairs the mirror refinement grows its basis to (``gisif mirror --refine-k``).
    signs : int
        Low eigenfunctions whose sign patterns give the mirror's candidate starts (``gisif.symmetry.signs``).
    kept : tuple of int
        The mirror refinement keeps the eigenvalue groups within this many low eigenfunctions as blocks of its
        functional maps; one search per value, the map of least ``mirror_energy`` kept.
    candidates : int
        Sign patterns tried (the most plausible, ``plausible_patterns``), besides the SFD map.
    coarse_k, coarse_step, sample : int
        The candidates are refined to ``coarse_k`` eigenfunctions, ``coarse_step`` more per iteration, on an
        area-weighted sample of ``sample`` vertices, before the best is chosen.
    fine_step, fine_sample : int
        The chosen one is refined on from ``coarse_k`` to ``refine_k``, ``fine_step`` more per iteration, on
        ``fine_sample`` vertices; every vertex is mapped once at the end.
    sources : int
        Geodesic sources of the distortions (candidates, reports, group elements).
    max_fixed : float
        Largest area fraction an accepted mirror moves by less than ``fixed_band``·√area.
    fixed_band : float
        See ``max_fixed``.
    max_orientation : float
        Largest orientation (``gisif.symmetry.metrics.map_orientation``: −1 reverses it everywhere) of an
        accepted mirror: −0.75, at least 7/8 of the area reversed (chosen on each half of the 45 shared shapes:
        −0.761 and −0.747).
    max_order : int
        Largest group ``symmetries`` looks for (``gisif symmetries --max-order``).
    anchors, anchor_candidates, orbit_candidates, max_misses : int
        The group search tries the candidate images of the best ``anchors`` of ``anchor_candidates`` seeded
        vertices (their orbits' gaps looked for among ``orbit_candidates`` SFD minima) until ``max_misses``
        in a row give no new element.
    heat_times : tuple of float
        Heat kernel times (units of the area) of the search's initial maps.
    search_sample, search_coarse, search_final : int
        The search refines on ``search_sample`` vertices, on the whole basis (``search_final`` iterations at
        most) and, where that fails, again from ``search_coarse`` eigenfunctions upwards.
    search_growth : float
        Growth of the search's basis per iteration (at group boundaries).
    verify_k : int
        Eigenfunctions up to which the search's functional maps are block orthogonal along the groups.
    residual_ratio, residual_floor, max_residual : float
        An element is accepted when its eigenspace residual is at most ``residual_ratio`` times the best
        non-identity element's, or at most ``residual_floor``, and never above ``max_residual``.
    probe_time, probe_sample, same_element : float, int, float
        Two maps are the same element when the images of ``probe_sample`` vertices lie within
        ``same_element`` (relative to random pairs) in diffusion coordinates of time ``probe_time``·area;
        a composition farther than twice that from every element matches none.
    seed : int
        Seeds the vertex samples and the anchors.

    Examples
    --------
    >>> SymmetryParams().replace(refine_k=120).refine_k
    120
    >>> SymmetryParams(refine_k=4)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    gisif.errors.ParameterError: refine_k = 4 must be at least 8 (the refinement starts from ...); pass a ...
    """

    refine_k: int = 200
    signs: int = 6
    kept: tuple = (7, 15)
    candidates: int = 8
    coarse_k: int = 40
    coarse_step: int = 2
    sample: int = 1000
    fine_step: int = 8
    fine_sample: int = 2500
    sources: int = 8
    max_fixed: float = 0.3
    fixed_band: float = 0.05
    max_orientation: float = -0.75
    max_order: int = 120
    anchors: int = 2
    anchor_candidates: int = 16
    orbit_candidates: int = 256
    max_misses: int = 10
    heat_times: tuple = (0.005, 0.02, 0.08)
    search_sample: int = 1000
    search_coarse: int = 8
    search_final: int = 3
    search_growth: float = 1.4
    verify_k: int = 30
    residual_ratio: float = 4.0
    residual_floor: float = 1e-6
    max_residual: float = 0.3
    probe_time: float = 0.002
    probe_sample: int = 100
    same_element: float = 0.25
    seed: int = 0

    def __post_init__(self):
        for name in ("refine_k", "signs", "candidates", "coarse_k", "coarse_step", "sample", "fine_step",
                     "fine_sample", "sources", "max_order", "anchors", "anchor_candidates", "orbit_candidates",
                     "max_misses", "search_sample", "search_coarse", "search_final", "verify_k", "probe_sample"):
            object.__setattr__(self, name, integer(getattr(self, name), name, low=1))
        object.__setattr__(self, "seed", integer(self.seed, "seed", low=0))
        for name in ("max_fixed", "fixed_band", "residual_ratio", "residual_floor", "max_residual",
                     "probe_time", "same_element"):
            number(getattr(self, name), name, low=0)
        number(self.max_orientation, "max_orientation", low=-1.0)
        number(self.search_growth, "search_growth", low=1.0, strict=True)
        for name, each in (("heat_times", lambda t: number(t, "heat_times", low=0, strict=True)),
                           ("kept", lambda count: integer(count, "kept", low=1))):
            values = instance(getattr(self, name), (tuple, list), name, "a tuple of numbers")
            object.__setattr__(self, name, tuple(each(value) for value in values))
        if not self.kept:
            raise ParameterError("kept must hold at least one count of eigenfunctions", arguments=("kept",))
        for name in ("refine_k", "coarse_k"):
            if getattr(self, name) < self.signs + 2:
                raise ParameterError(f"{name} = {getattr(self, name)} must be at least {self.signs + 2} "
                                     f"(the refinement starts from signs + 1 = {self.signs + 1} eigenfunctions); "
                                     f"pass a larger {name}",
                                     arguments=(name,))

    def replace(self, **changes) -> SymmetryParams:
        """A copy with some fields changed (validated again)."""
        return replaced(self, changes, "symmetry")

    def to_json(self) -> dict:
        """The fields as a JSON-ready dict."""
        return {**dataclasses.asdict(self), "heat_times": list(self.heat_times), "kept": list(self.kept)}


def default_refine_k(n: int) -> int:
    """The refinement's eigenpairs on a shape of ``n`` vertices by default: ``SymmetryParams.refine_k``, at most
    ``n - 1`` (the command line's default ``--refine-k`` and ``Analysis.symmetry_params``).

    Examples
    --------
    >>> default_refine_k(5000), default_refine_k(150)
    (200, 149)
    """
    return min(SymmetryParams.refine_k, n - 1)


def settings(params, context) -> tuple[SymmetryParams, SymmetryContext]:
    """``params`` and ``context`` as given, or the defaults for None; another type is an ``ArgumentTypeError``.

    Examples
    --------
    >>> settings(None, None)[0] == SymmetryParams()
    True
    >>> settings("x", None)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    gisif.errors.ArgumentTypeError: params = 'x' must be a SymmetryParams or None, not str
    """
    params = SymmetryParams() if params is None else instance(params, SymmetryParams, "params",
                                                               "a SymmetryParams or None")
    context = SymmetryContext() if context is None else instance(context, SymmetryContext, "context",
                                                                  "a SymmetryContext or None")
    return params, context


def as_input(x, refine_k: int) -> SymmetryInput:
    """``x`` itself when it is a ``SymmetryInput``, else ``x.symmetry_input(refine_k)`` (a ``gisif.Analysis``
    makes its own, with ``refine_k`` eigenpairs).

    Examples
    --------
    >>> as_input(None, 200)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    gisif.errors.ParameterError: x = None must be a SymmetryInput or a gisif.Analysis (which makes one: ...)
    """
    if isinstance(x, SymmetryInput):
        return x
    if not callable(getattr(x, "symmetry_input", None)):
        raise ParameterError(f"x = {x!r} must be a SymmetryInput or a gisif.Analysis (which makes one: "
                             "analysis.symmetry_input())", arguments=("x",))
    return x.symmetry_input(refine_k)
