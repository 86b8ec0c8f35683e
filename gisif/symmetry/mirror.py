"""Mirror maps of shapes with a dominant reflection: several starts, refined, the best kept, then refined further.

A reflection's functional map is an orthogonal involution, block diagonal along the eigenvalue
groups of the low eigenfunctions (``mirror_projection``). ``mirror_maps``:

1. the raw map: each vertex's best SFD match outside its neighbourhood (``raw_mirror``);
2. the starts: the raw map and the ``candidates`` most plausible sign patterns of the first
   ``signs`` eigenfunctions (``gisif.symmetry.signs``);
3. each start refined by ZoomOut to ``coarse_k`` eigenfunctions on a vertex sample
   (``gisif.symmetry.refine``); starts that converge to the same map count once;
4. the candidate kept: the least distorting (``GeodesicDistortion``) per unit of reversed orientation
   and covered area (``mirror_energy``), among those that reverse the orientation (on a point cloud,
   that fix at most ``max_fixed`` of the area);
5. that candidate refined on to ``refine_k`` eigenfunctions, every vertex mapped at the end
   (``refine_mirror``), and reported (``mirror_report``: accepted as a mirror or why not).

Steps 3–5 run once per ``SymmetryParams.kept`` (how many low eigenfunctions the projection keeps as blocks:
how far a near symmetry keeps the eigenspaces differs between shapes), the refinement to the groups' basis
(``decision_size``); the refined map of least ``mirror_energy`` is refined on to ``refine_k`` (``hypothesis``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..invariants.selfmap import EXCLUDE, sample_vertices, sfd_self_map
from ..shapes.shape import compact_repr
from .fmaps import blockwise, group_blocks, nearest_involution
from .inputs import SymmetryContext, SymmetryInput, SymmetryParams, as_input, settings
from .metrics import GeodesicDistortion, coverage, fixed_fraction, map_orientation, mirror_report
from .refine import Projection, full_map, refine
from .signs import pattern_map, plausible_patterns


@dataclass(frozen=True, eq=False)
class Candidate:
    """One start of the mirror search after the coarse refinement.

    Attributes
    ----------
    start : str, ``"sfd"`` (the raw map) or the sign pattern (``+-…``) of eigenfunctions 1 … ``signs``
    map : (n,) int array, every vertex mapped from the coarse functional map
    orientation, distortion, coverage, fixed : float, ``map_orientation`` (NaN on a point cloud),
        ``GeodesicDistortion``, ``coverage`` and ``fixed_fraction``
    same_as : str or None, the earlier start it converged to (then it is not scored)
    """

    start: str
    map: np.ndarray
    orientation: float = float("nan")
    distortion: float = float("nan")
    coverage: float = float("nan")
    fixed: float = float("nan")
    same_as: str | None = None

    def energy(self, max_fixed: float) -> float:
        """``mirror_energy``: lower is better; infinite for a map that does not reverse the orientation (on a
        point cloud, that fixes more than ``max_fixed`` of the area) or a start that is an earlier one again."""
        if self.same_as is not None:
            return float("inf")
        if np.isnan(self.orientation):  # a point cloud: no orientation to tell a mirror from the identity
            return mirror_energy(self.distortion, -1.0, self.coverage) if self.fixed <= max_fixed else float("inf")
        return mirror_energy(self.distortion, self.orientation, self.coverage)

    def as_dict(self, max_fixed: float) -> dict:
        return {"start": self.start, "orientation": self.orientation, "distortion": self.distortion,
                "coverage": self.coverage, "fixed": self.fixed, "energy": self.energy(max_fixed),
                "same_as": self.same_as}


@dataclass(frozen=True, eq=False, repr=False)
class MirrorMaps:
    """``mirror_maps``'s result: the ``raw`` and ``refined`` maps (each vertex's mirror partner), their
    ``reports`` (``"raw"``, ``"refined"``: ``MapReport``), the ``candidates`` tried, the start ``chosen`` and the
    projection it was refined with (``kept``), and the ``hypotheses`` (one per ``SymmetryParams.kept``)."""

    raw: np.ndarray
    refined: np.ndarray
    reports: dict
    candidates: list
    chosen: str
    kept: int
    hypotheses: list

    def __repr__(self) -> str:
        report = self.reports["refined"]
        return compact_repr("MirrorMaps", refined=self.refined, chosen=self.chosen, kept=self.kept,
                            accepted=report.accepted)


def mirror_energy(distortion: float, orientation: float, coverage: float) -> float:
    """``distortion / (−orientation · coverage)``: an isometry (distortion 0) that reverses the orientation
    everywhere (−1) and reaches the whole surface (coverage 1) is best; a map that keeps the orientation on
    balance (≥ 0), such as the identity, is no mirror (∞).

    Examples
    --------
    >>> mirror_energy(0.01, -1.0, 1.0), round(mirror_energy(0.01, -0.5, 0.8), 6), mirror_energy(0.0, 1.0, 1.0)
    (0.01, 0.025, inf)
    """
    if not orientation < 0 or not coverage > 0:
        return float("inf")
    return float(distortion / (-orientation * coverage))


def mirror_projection(x: SymmetryInput, kept: int) -> Projection:
    """The refinement's projection: the nearest orthogonal involution, block by block along the eigenvalue
    groups that end within the first ``kept`` eigenfunctions (the low ones, whose eigenspaces a reflection
    keeps), one block beyond (where a near symmetry mixes close eigenvalues)."""
    def project(C: np.ndarray) -> np.ndarray:
        return blockwise(C, group_blocks(x.groups, len(C), kept), nearest_involution)

    return project


def raw_mirror(x: SymmetryInput) -> np.ndarray:
    """Each vertex's best SFD match farther than ``EXCLUDE``·√area from itself (``sfd_self_map``)."""
    return sfd_self_map(x.sfe, x.shape.V, EXCLUDE * x.scale)


def linear_schedule(start: int, stop: int, step: int) -> list[int]:
    """Basis sizes ``start, start + step, …`` up to ``stop`` (which ends it).

    Examples
    --------
    >>> linear_schedule(7, 20, 4)
    [7, 11, 15, 19, 20]
    """
    return list(range(start, stop, step)) + [stop]


def coarse_spectrum(x: SymmetryInput, params: SymmetryParams):
    """The eigenpairs the candidates are refined on: ``coarse_k`` (at most ``refine_k``, at most all there are)."""
    return x.eigenpairs(min(params.coarse_k, params.refine_k))


def coarse_sample(x: SymmetryInput, params: SymmetryParams) -> np.ndarray:
    """The vertices the candidates are refined on (``sample``, area-weighted, seeded)."""
    return sample_vertices(x.spectrum.mass, params.sample, params.seed)


def starts(x: SymmetryInput, raw: np.ndarray, params: SymmetryParams) -> list[tuple[str, np.ndarray, int]]:
    """The raw map and the ``candidates`` most plausible sign patterns' start maps (on ``coarse_sample``), each
    with its first basis size."""
    spectrum, ids = coarse_spectrum(x, params), coarse_sample(x, params)
    patterns, _ = plausible_patterns(spectrum, params.signs, ids, params.candidates)
    found = [("sfd", raw, params.signs)]
    for pattern in patterns:
        found.append(("".join("+" if s > 0 else "-" for s in pattern), pattern_map(spectrum, pattern, ids),
                      params.signs + 1))
    return found


def coarse_candidates(x: SymmetryInput, begin: list[tuple[str, np.ndarray, int]], params: SymmetryParams,
                      context: SymmetryContext, kept: int, distortion: GeodesicDistortion | None = None
                      ) -> list[Candidate]:
    """Every start of ``begin`` (``starts``) refined to ``coarse_k`` eigenfunctions (``mirror_projection``
    keeping ``kept``) on ``coarse_sample`` and scored (``distortion``: ``mirror_distortion`` by default); a start
    whose sample images agree with an earlier candidate's on most of the sample is that candidate again."""
    spectrum, workers = coarse_spectrum(x, params), context.threads()
    ids = coarse_sample(x, params)
    project = mirror_projection(x, kept)
    distortion = distortion or mirror_distortion(x, params)
    found: list[Candidate] = []
    sampled: dict[str, np.ndarray] = {}  # the scored candidates' images of the sample
    for name, T0, first in begin:
        T, C = refine(spectrum, T0, linear_schedule(first, spectrum.k, params.coarse_step), project, ids, workers)
        same = next((other for other, images in sampled.items() if np.mean(images == T[ids]) > 0.5), None)
        if same is not None:
            found.append(Candidate(name, T, same_as=same))
            continue
        sampled[name] = T[ids]
        T = full_map(spectrum, C, workers)
        orientation = float("nan") if x.shape.F is None else map_orientation(T, x.shape.V, x.shape.F)
        found.append(Candidate(name, T, orientation, distortion(T), coverage(T, spectrum.mass),
                               fixed_fraction(T, x.shape.V, spectrum.mass, params.fixed_band * x.scale)))
    return found


def refine_mirror(x: SymmetryInput, T: np.ndarray, params: SymmetryParams | None = None,
                  context: SymmetryContext | None = None, kept: int | None = None,
                  span: tuple[int, int] | None = None) -> np.ndarray:
    """A mirror map refined by ZoomOut among involutions (``mirror_projection`` keeping ``kept``, by default
    ``kept[0]``) from ``coarse_k`` to ``refine_k`` eigenfunctions (or over ``span``, the first and last basis
    size) on a vertex sample (``fine_sample``), every vertex mapped at the end.

    ``mirror_maps`` applies it to the chosen candidate, ``gisif.symmetries`` to each orientation-reversing
    involution it finds (one code path for both).

    Examples
    --------
    >>> import gisif
    >>> from gisif.synthetic import creature
    >>> c = creature(2)
    >>> x = gisif.analyze(c.shape, k=40, solve_k=60).symmetry_input(60)
    >>> bool(np.mean(refine_mirror(x, c.perms[1], SymmetryParams(refine_k=60)) == c.perms[1]) > 0.95)
    True
    """
    params, context = settings(params, context)
    first, stop = span or (coarse_spectrum(x, params).k, x.eigenpairs(params.refine_k).k)
    spectrum, workers = x.eigenpairs(stop), context.threads()
    ids = sample_vertices(spectrum.mass, params.fine_sample, params.seed)
    project = mirror_projection(x, params.kept[0] if kept is None else kept)
    _, C = refine(spectrum, T, linear_schedule(first, stop, params.fine_step), project, ids, workers)
    return full_map(spectrum, C, workers)


def mirror_maps(x: SymmetryInput, params: SymmetryParams | None = None,
                context: SymmetryContext | None = None) -> MirrorMaps:
    """The raw mirror map (SFD matches beyond ``EXCLUDE``·√area), its refinement, and their reports.

    Parameters
    ----------
    x : SymmetryInput or gisif.Analysis
        ``gisif.Analysis.symmetry_input(refine_k)`` makes one with the eigenpairs the refinement needs (an
        analysis given here makes its own: ``as_input``).
    params : SymmetryParams, optional
        ``refine_k``, the starts (``signs``, ``candidates``), the schedules and samples.
    context : SymmetryContext, optional
        Progress (the name of each stage as it starts) and threads.

    Returns
    -------
    MirrorMaps

    Examples
    --------
    >>> import gisif
    >>> from gisif.synthetic import creature
    >>> c = creature(2)
    >>> found = mirror_maps(gisif.analyze(c.shape, k=40, solve_k=60).symmetry_input(60), SymmetryParams(refine_k=60))
    >>> bool(np.mean(found.refined == c.perms[1]) > 0.95), found.reports["refined"].accepted
    (True, True)
    """
    params, context = settings(params, context)
    x = as_input(x, params.refine_k)
    context.report("raw mirror map")
    raw = raw_mirror(x)
    distortion = mirror_distortion(x, params)
    begin = starts(x, raw, params)
    middle = decision_size(x, params)
    found = [hypothesis(x, begin, params, context, kept, distortion, middle) for kept in params.kept]
    best = min(found, key=lambda h: h.energy)  # of equal energy the first
    refined, report = best.refined, best.report
    top = x.eigenpairs(params.refine_k).k
    if top > middle:
        context.report(f"refinement (k = {top})")
        refined = refine_mirror(x, refined, params, context, best.kept, (middle, top))
        report = mirror_report(x, refined, params, distortion)
    reports = {"raw": mirror_report(x, raw, params, distortion), "refined": report}
    return MirrorMaps(raw, refined, reports, [c.as_dict(params.max_fixed) for h in found for c in h.candidates],
                      best.start, best.kept, [h.as_dict() for h in found])


def decision_size(x: SymmetryInput, params: SymmetryParams) -> int:
    """The basis on which the hypotheses' refined maps are compared: the groups' basis (the analysis's ``k``,
    about), within ``coarse_k`` … ``refine_k``; the chosen one alone is refined on to ``refine_k``."""
    top = x.eigenpairs(params.refine_k).k
    return int(min(top, max(x.basis, coarse_spectrum(x, params).k)))


def mirror_distortion(x: SymmetryInput, params: SymmetryParams) -> GeodesicDistortion:
    """The ``GeodesicDistortion`` that ranks candidates and reports maps: ``sources`` seeded sources,
    ``sample`` targets (its distances computed once for all)."""
    return GeodesicDistortion.sampled(x.geodesics, x.spectrum.mass, params.sources, params.sample, params.seed)


@dataclass(frozen=True, eq=False)
class Hypothesis:
    """The mirror search under one projection (``kept`` eigenfunctions as blocks): its candidates, the start
    chosen among them, that start's ``refined`` map, its ``report`` and ``energy`` (``map_energy``)."""

    kept: int
    candidates: list
    start: str
    refined: np.ndarray
    report: object
    energy: float

    def as_dict(self) -> dict:
        return {"kept": self.kept, "start": self.start, "energy": self.energy, "accepted": self.report.accepted}


def hypothesis(x: SymmetryInput, begin: list, params: SymmetryParams, context: SymmetryContext, kept: int,
               distortion: GeodesicDistortion, stop: int) -> Hypothesis:
    """Coarse candidates under ``mirror_projection(x, kept)``, the best (``Candidate.energy``; where none
    reverses the orientation the most reversing, to be reported) refined to ``stop`` eigenfunctions and scored."""
    context.report(f"candidates (blocks within {kept} eigenfunctions)")
    candidates = coarse_candidates(x, begin, params, context, kept, distortion)
    best = min((c for c in candidates if c.same_as is None),
               key=lambda c: (c.energy(params.max_fixed), np.nan_to_num(c.orientation, nan=0.0)))
    context.report(f"refinement (k = {stop})")
    refined = refine_mirror(x, best.map, params, context, kept, (coarse_spectrum(x, params).k, stop))
    report = mirror_report(x, refined, params, distortion)
    return Hypothesis(kept, candidates, best.start, refined, report, map_energy(x, refined, report, params))


def map_energy(x: SymmetryInput, T: np.ndarray, report, params: SymmetryParams) -> float:
    """``mirror_energy`` of a map from its ``report`` (on a point cloud: infinite where it fixes more than
    ``max_fixed`` of the area, else as if it reversed the orientation everywhere)."""
    cover = coverage(T, x.spectrum.mass)
    if report.orientation is None:
        return mirror_energy(report.distortion, -1.0, cover) if report.fixed_fraction <= params.max_fixed else np.inf
    return mirror_energy(report.distortion, report.orientation, cover)


def accepted_mirror(found: MirrorMaps) -> np.ndarray | None:
    """The refined map as a (1, n) array of verified symmetry maps when its report accepts it as a mirror,
    else None (the form ``gisif.symmetry_orbit`` takes as ``maps``)."""
    return found.refined[None, :] if found.reports["refined"].accepted else None
