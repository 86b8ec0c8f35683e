"""``Analysis``: what ``analyze`` computed for one shape, and the common questions asked of it."""

from __future__ import annotations

import warnings
from collections import Counter
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from ..errors import GisifWarning, named
from ..invariants.descriptors import hks, wks
from ..invariants.embedding import sfd
from ..invariants.groups import group_means, multiplicities
from ..shapes.shape import Shape, vertex_id
from ..spectral.spectrum import Spectrum
from ..symmetry.inputs import SymmetryContext, SymmetryInput, settings
from ..symmetry.params import SMOOTHING, SymmetryParams, default_refine_k
from ..version import __version__
from .params import Params

if TYPE_CHECKING:  # the symmetry tools load when first asked for: `gisif analyze` needs none of them (30 ms)
    from ..symmetry.applications.orbits import Orbit
    from ..symmetry.mirror import MirrorMaps

#: Unit of ``eps``, written beside it in the JSON summary.
EPS_UNITS = "4*pi/area (Weyl mean spacing)"


#: Largest overlap ``|φᵀ S ψ|`` between an eigenvector of a new solve beyond an analysis's groups and the
#: analysis's own group eigenvectors for the two to be joined (``with_head``): rounding error of both solves.
HEAD_OVERLAP = 1e-6


def with_head(solved: Spectrum, own: Spectrum, basis: int) -> Spectrum:
    """``solved`` with its first ``basis`` eigenpairs replaced by ``own``'s (the analysis's, which its groups,
    GISIFs and functional maps refer to) where both solves split the spectrum there alike: every later
    eigenvector of ``solved`` S-orthogonal to ``own``'s first ``basis`` (``HEAD_OVERLAP``); else ``solved``.

    Examples
    --------
    >>> from gisif.synthetic import creature
    >>> from gisif.spectral.operators import laplace_beltrami
    >>> from gisif.spectral.spectrum import eigenpairs
    >>> L, s = laplace_beltrami(creature(1).shape)
    >>> own, more = eigenpairs(L, s, 10), eigenpairs(L, s, 30)
    >>> joined = with_head(more, own, 8)
    >>> bool(np.array_equal(joined.eigenvectors[:, :8], own.eigenvectors[:, :8])), joined.k
    (True, 30)
    """
    head = own.eigenvectors[:, :basis]
    overlap = np.abs(head.T @ (solved.mass[:, None] * solved.eigenvectors[:, basis:]))
    if overlap.size and overlap.max() > HEAD_OVERLAP:
        return solved
    vectors = np.hstack([head, solved.eigenvectors[:, basis:]])
    values = np.concatenate([own.eigenvalues[:basis], solved.eigenvalues[basis:]])
    return Spectrum(values, vectors, solved.mass, {**solved.info, "head_from_analysis": basis})


@dataclass(eq=False)
class Memo:
    """What an ``Analysis`` computed once and keeps (it is not part of the result: a copy starts without it):
    ``inputs``, its ``SymmetryInput`` first and then one per further solve (by eigenpairs), and ``mirrors``, the
    mirror maps by ``SymmetryParams``."""

    inputs: list = field(default_factory=list)
    mirrors: dict = field(default_factory=dict)


@dataclass(frozen=True, eq=False, repr=False)
class Analysis:
    r"""Everything ``analyze`` computed for one shape.

    Attributes
    ----------
    shape : Shape
    spectrum : Spectrum
        The first ``k`` eigenpairs.
    groups : (g, 2) int array
        Complete groups of repeated eigenvalues, half-open ranges into the spectrum.
    gisifs : (n, g) float array
        One GISIF per group (the first is the constant of λ₀ = 0).
    sfe_columns : (m,) int array
        Which GISIFs make up the SFE.
    sfe : (n, m) float array
        Symmetry-factored embedding.
    params : Params
        The parameters that produced the result (``operator`` resolved for the shape).
    next_eigenvalue : float
        The eigenvalue after the k-th, which tells whether the last group is complete.
    timings : dict
        Seconds per stage.
    evidence : list of dict
        Per group, why it was formed (``eps="auto"``: gaps, invariance, confidence;
        see ``gisif.invariants.multiplicity``) and, with ``select="auto"``, its invariance
        error ``sfe_error``; empty for the paper's fixed ε and first-m choice.
    warnings : tuple of str
        What validation reported but allowed (e.g. boundaries); also issued with ``warnings.warn``.
    version : str
        The gisif version that computed it.
    extended : Spectrum or None
        Every eigenpair solved (``analyze(..., solve_k=...)``: at least ``k`` + 1; more where a symmetry
        map is refined on more, ``refine_k``); not saved (None for a result read back).

    Examples
    --------
    >>> import gisif
    >>> from gisif.synthetic import star
    >>> a = gisif.analyze(star(1).shape, k=30)
    >>> print(repr(a).replace("; ", ";\n"))
    <gisif.Analysis of star: 182 vertices, k = 30, eps = auto, select = auto;
    18 groups (multiplicity 1 ×7, 2 ×11), SFE of 17 GISIFs>
    >>> len(a.orbit(0).ids), a.segment(4).shape, a.hks().shape
    (2, (182,), (182, 100))
    """

    shape: Shape
    spectrum: Spectrum
    groups: np.ndarray
    gisifs: np.ndarray
    sfe_columns: np.ndarray
    sfe: np.ndarray
    params: Params = field(default_factory=Params)
    next_eigenvalue: float = float("nan")
    timings: dict = field(default_factory=dict)
    evidence: list = field(default_factory=list)
    warnings: tuple = ()
    version: str = __version__
    extended: Spectrum | None = field(default=None, compare=False)
    memo: Memo = field(default_factory=lambda: Memo(), init=False, repr=False, compare=False)

    def __repr__(self) -> str:
        counts = ", ".join(f"{m} ×{c}" for m, c in sorted(Counter(self.multiplicities.tolist()).items()))
        p = self.params
        return (f"<gisif.Analysis of {self.shape.name}: {self.shape.n_vertices} vertices, k = {self.spectrum.k}, "
                f"eps = {p.eps}, select = {p.select}; {len(self.groups)} groups (multiplicity {counts}), "
                f"SFE of {len(self.sfe_columns)} GISIFs>")

    @property
    def group_values(self) -> np.ndarray:
        """Mean eigenvalue of each group."""
        return group_means(self.spectrum.eigenvalues, self.groups)

    @property
    def multiplicities(self) -> np.ndarray:
        """Number of eigenvalues in each group."""
        return multiplicities(self.groups)

    @property
    def dropped_incomplete_group(self) -> bool:
        """Whether the k-th eigenpair cut a group, which was then left out."""
        return bool(self.groups.size == 0 or self.groups[-1, 1] < self.spectrum.k)

    def group_table(self) -> list[dict]:
        """One row per group: index, range, mean eigenvalue, multiplicity, whether in the SFE, and its evidence."""
        in_sfe = set(self.sfe_columns.tolist())
        evidence = self.evidence or [{}] * len(self.groups)
        return [
            {"group": i, "start": int(a), "stop": int(b), "eigenvalue": float(v), "multiplicity": int(b - a),
             "in_sfe": i in in_sfe, **extra}
            for i, ((a, b), v, extra) in enumerate(zip(self.groups, self.group_values, evidence))
        ]

    def record(self) -> dict:
        """The ``parameters`` of the JSON summary: the parameters and what the run found about them."""
        return {**self.params.to_json(), "eps_units": EPS_UNITS, "m_used": len(self.sfe_columns),
                "solver": self.spectrum.info, "dropped_incomplete_group": self.dropped_incomplete_group,
                "next_eigenvalue": self.next_eigenvalue, "gisif_version": self.version,
                "warnings": list(self.warnings)}

    def sfd(self, source: int) -> np.ndarray:
        """Symmetry-factored distance from vertex ``source`` to every vertex (``gisif.sfd``).

        ``ParameterError`` for a ``source`` that is not a vertex id (negative, too large, not an integer).
        """
        return sfd(self.sfe, source)

    def hks(self, times: np.ndarray | None = None) -> np.ndarray:
        """Heat kernel signature (n, t) at ``times`` (Sun et al.'s 100 log-spaced times by default)."""
        return hks(self.spectrum, times)

    def wks(self, energies: np.ndarray | None = None, sigma: float | None = None) -> np.ndarray:
        """Wave kernel signature (n, e) at log-energies ``energies`` (Aubry et al.'s 100 by default)."""
        return wks(self.spectrum, energies, sigma)

    @property
    def graph(self):
        """Vertex adjacency (mesh edges or a k-NN graph), built once for the orbit searches."""
        return self._base_input.graph

    @property
    def _base_input(self) -> SymmetryInput:
        """The analysis as the symmetry tools take it, with the eigenpairs solved with it (made once)."""
        if not self.memo.inputs:
            self.memo.inputs.append(SymmetryInput(self.shape, self.extended or self.spectrum, self.groups, self.sfe,
                                                  self.params.operator, self.params.mass))
        return self.memo.inputs[0]

    def symmetry_input(self, refine_k: int | None = None, cache=None, threads: int = 1) -> SymmetryInput:
        """This analysis as the symmetry tools take it (``gisif.symmetry.inputs.SymmetryInput``), with at least
        ``refine_k`` eigenpairs (capped at the vertex count − 1, with a ``GisifWarning``): those already solved
        (``analyze(..., solve_k=refine_k)`` solves them with the analysis), else one more solve, through ``cache``
        when given, on ``threads`` BLAS threads. ``refine_k=None``: the eigenpairs solved with the analysis (the
        orbits and the segmentation need no more)."""
        if refine_k is None:
            return self._base_input
        need = min(refine_k, self.shape.n_vertices - 1)
        if need < refine_k:
            warnings.warn(f"{named('refine_k')} = {refine_k} eigenpairs need more than the shape's "
                          f"{self.shape.n_vertices} vertices; using {named('refine_k')} = {need}", GisifWarning,
                          stacklevel=3)
        found = next((x for x in [self._base_input, *self.memo.inputs] if x.spectrum.k >= need), None)
        if found is not None:
            return found
        from ..spectral.cache import cached_eigenpairs
        from ..spectral.operators import laplace_beltrami

        L, s = laplace_beltrami(self.shape, mass=self.params.mass, operator=self.params.operator)
        solved = with_head(cached_eigenpairs(self.shape, L, s, need, self.params.operator, self.params.mass, cache,
                                             threads),
                           self.spectrum, int(self.groups[-1, 1]))
        made = SymmetryInput(self.shape, solved, self.groups, self.sfe, self.params.operator, self.params.mass)
        self.memo.inputs.append(made)  # solved once
        return made

    def symmetry_params(self) -> SymmetryParams:
        """The default ``SymmetryParams`` for this shape: ``refine_k`` capped at the vertex count − 1 (as the
        command line's default ``--refine-k``)."""
        return SymmetryParams(refine_k=default_refine_k(self.shape.n_vertices))

    def mirror_maps(self, params: SymmetryParams | None = None, cache=None,
                    context: SymmetryContext | None = None) -> MirrorMaps:
        """The mirror maps and their reports (``gisif.mirror_maps``), computed once per ``params`` (by default
        ``symmetry_params()``)."""
        from ..symmetry.mirror import mirror_maps

        params = self.symmetry_params() if params is None else settings(params, None)[0]
        mirrors = self.memo.mirrors
        if params not in mirrors:
            threads = settings(None, context)[1].threads()
            mirrors[params] = mirror_maps(self.symmetry_input(params.refine_k, cache, threads), params, context)
        return mirrors[params]

    def orbit(self, source: int, maps: np.ndarray | None = None, mirror: bool = True,
              params: SymmetryParams | None = None, cache=None) -> Orbit:
        """The detected symmetry orbit of vertex ``source``, as ``gisif orbits`` finds it
        (``gisif.symmetry.applications.orbits.orbit_of``): the SFD minima below an exact symmetry's gap, otherwise
        the source and its images under ``maps`` (by default the refined mirror map where its report accepts it;
        ``mirror=False``: the SFD rule alone, ``gisif orbits --no-mirror``). ``ParameterError`` for a ``source``
        that is not a vertex id (negative, too large, not an integer)."""
        from ..symmetry.applications.orbits import orbit_of
        from ..symmetry.mirror import accepted_mirror

        source = vertex_id(source, self.shape.n_vertices)
        if maps is None and mirror:
            maps = accepted_mirror(self.mirror_maps(params, cache))
        return orbit_of(self._base_input, source, maps)

    def segment(self, clusters: int, seed: int = 0, smoothing: float = SMOOTHING) -> np.ndarray:
        """Symmetry-aware segmentation into ``clusters`` labels (``gisif.segment_analysis``)."""
        from ..symmetry.applications.segmentation import segment_analysis

        return segment_analysis(self._base_input, clusters, seed, smoothing)

    def mirror(self, refine_k: int | None = None, cache=None) -> tuple[np.ndarray, np.ndarray]:
        """The raw and refined mirror maps, each vertex to its partner (``gisif.mirror_maps``), refined to
        ``refine_k`` eigenpairs (by default ``symmetry_params()``'s)."""
        params = self.symmetry_params() if refine_k is None else SymmetryParams(refine_k=refine_k)
        found = self.mirror_maps(params, cache)
        return found.raw, found.refined

    def symmetries(self, params: SymmetryParams | None = None, cache=None, context: SymmetryContext | None = None):
        """Every intrinsic symmetry as a map, and their group (``gisif.symmetries`` on ``symmetry_input(refine_k)``,
        given the mirror maps where they were computed already; ``params`` by default ``symmetry_params()``)."""
        from ..symmetry.group import symmetries

        params = self.symmetry_params() if params is None else settings(params, None)[0]
        x = self.symmetry_input(params.refine_k, cache, settings(None, context)[1].threads())
        return symmetries(x, params, context, mirror=self.memo.mirrors.get(params))
