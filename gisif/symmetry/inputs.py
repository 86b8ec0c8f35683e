"""What the symmetry tools take: the shape's spectral data (``SymmetryInput``) and how they run
(``SymmetryContext``); their parameters are in ``gisif.symmetry.params``.

``SymmetryInput`` is a frozen value of the lower layers (shape, certified spectrum, eigenvalue
groups, SFE, operator settings): ``gisif.Analysis.symmetry_input`` makes one from an analysis, so
nothing in ``gisif.symmetry`` depends on the analysis layer, and the spectrum it holds already has
the eigenpairs the refinements use (one solve per command). Its precomputations (the neighbourhood
graph, the geodesic distance solver) are built once, when first asked for.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..checks import instance
from ..errors import ParameterError, named
from ..shapes.shape import Shape
from ..spectral.spectrum import Spectrum
from .params import SymmetryParams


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
            raise ParameterError(f"{named('spectrum')} ({self.spectrum.eigenvectors.shape[0]} rows) and {named('sfe')} "
                                 f"({self.sfe.shape[0]} rows) must have one row per vertex ({n})")
        if len(self.groups) == 0 or int(self.groups[-1, 1]) > self.spectrum.k:
            raise ParameterError(f"{named('groups')} must be non-empty ranges within the spectrum's {self.spectrum.k} "
                                 "eigenpairs")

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
        """Vertex adjacency (``gisif.symmetry.minima.neighbourhood_graph``), built once."""
        from .minima import neighbourhood_graph

        return neighbourhood_graph(self.shape)

    @cached_property
    def geodesics(self):
        """The prefactored heat-method distances (``gisif.shapes.geodesics.GeodesicDistances``), built once."""
        from ..shapes.geodesics import GeodesicDistances

        return GeodesicDistances(self.shape)


@dataclass(frozen=True)
class SymmetryContext:
    """How the symmetry tools run: ``progress`` is called with the name of each stage as it starts;
    ``workers`` is the thread count of the nearest-neighbour searches (None: one; the command line passes its
    symmetry stage's, ``gisif.threads.stage_threads``), which give the same maps on any count. Where
    ``Analysis.symmetry_input`` still has eigenpairs to solve, the solve runs on as many BLAS threads.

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
        return self.workers or 1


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


def checked_input(x) -> SymmetryInput:
    """``x`` if it is a ``SymmetryInput``; otherwise an ``ArgumentTypeError`` saying how to make one.

    Examples
    --------
    >>> checked_input(None)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    gisif.errors.ArgumentTypeError: x = None must be a SymmetryInput (gisif.Analysis.symmetry_input(refine_k) ...
    """
    return instance(x, SymmetryInput, "x", "a SymmetryInput (gisif.Analysis.symmetry_input(refine_k) makes one "
                                           "with the eigenpairs the refinement needs)")
