"""``Analysis``: what ``analyze`` computed for one shape, and the common questions asked of it."""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from ..invariants.descriptors import hks, wks
from ..invariants.embedding import sfd
from ..invariants.groups import group_means, multiplicities
from ..shapes.shape import Shape, vertex_id
from ..spectral.spectrum import Spectrum
from ..symmetry.mirror import REFINE_K, mirror_maps
from ..symmetry.orbits import SOURCE_BASIN, Orbit, neighbourhood_graph, symmetry_orbit
from ..symmetry.segmentation import SMOOTHING, segment_analysis
from ..version import __version__
from .params import Params

#: Unit of ``eps``, written beside it in the JSON summary.
EPS_UNITS = "4*pi/area (Weyl mean spacing)"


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

    @cached_property
    def graph(self):
        """Vertex adjacency (mesh edges or a k-NN graph), built once for the orbit searches."""
        return neighbourhood_graph(self.shape)

    def orbit(self, source: int, maps: np.ndarray | None = None) -> Orbit:
        """The detected symmetry orbit of vertex ``source`` (``gisif.symmetry_orbit``; minima within
        ``SOURCE_BASIN``·√area of the source count as its own basin, as in ``gisif orbits``). ``maps``:
        verified symmetry maps (e.g. ``gisif.symmetry.mirror.accepted_mirror``) for near symmetries.
        ``ParameterError`` for a ``source`` that is not a vertex id (negative, too large, not an integer)."""
        source = vertex_id(source, self.shape.n_vertices)
        basin = SOURCE_BASIN * np.sqrt(self.spectrum.area)
        return symmetry_orbit(self.sfe, self.graph, source, V=self.shape.V, basin=basin, maps=maps)

    def segment(self, clusters: int, seed: int = 0, smoothing: float = SMOOTHING) -> np.ndarray:
        """Symmetry-aware segmentation into ``clusters`` labels (``gisif.segment_analysis``)."""
        return segment_analysis(self, clusters, seed, smoothing)

    def mirror(self, refine_k: int = REFINE_K, cache=None) -> tuple[np.ndarray, np.ndarray]:
        """The raw and refined mirror maps, each vertex to its partner (``gisif.mirror_maps``)."""
        return mirror_maps(self, refine_k, cache)
