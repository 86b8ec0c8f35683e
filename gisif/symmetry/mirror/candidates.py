"""The mirror search's candidates: the starts (the raw SFD map and the most plausible sign patterns), each refined
on a coarse basis and scored, and per projection the hypothesis that the best of them is the mirror."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...invariants.selfmap import EXCLUDE, sample_vertices, sfd_self_map
from ..inputs import SymmetryContext, SymmetryInput
from ..maps.measures import GeodesicDistortion, coverage, fixed_fraction, map_orientation
from ..maps.signs import pattern_map, plausible_patterns
from ..maps.zoomout import full_map, zoomout
from ..params import MirrorParams
from .involution import linear_schedule, mirror_projection
from .refinement import coarse_size, refine_mirror
from .report import MapReport, mirror_report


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


def raw_mirror(x: SymmetryInput) -> np.ndarray:
    """Each vertex's best SFD match farther than ``EXCLUDE``·√area from itself (``sfd_self_map``)."""
    return sfd_self_map(x.sfe, x.shape.V, EXCLUDE * x.scale)


def coarse_sample(x: SymmetryInput, params: MirrorParams) -> np.ndarray:
    """The vertices the candidates are refined on (``sample``, area-weighted, seeded)."""
    return sample_vertices(x.spectrum.mass, params.sample, params.seed)


def starts(x: SymmetryInput, raw: np.ndarray, params: MirrorParams,
           workers: int = 1) -> list[tuple[str, np.ndarray, int]]:
    """The raw map and the ``candidates`` most plausible sign patterns' start maps (on ``coarse_sample``), each
    with its first basis size (the patterns ranked on ``workers`` threads)."""
    spectrum, ids = x.eigenpairs(coarse_size(x, params)), coarse_sample(x, params)
    patterns, _ = plausible_patterns(spectrum, params.signs, ids, params.candidates, workers)
    found = [("sfd", raw, params.signs)]
    for pattern in patterns:
        found.append(("".join("+" if s > 0 else "-" for s in pattern), pattern_map(spectrum, pattern, ids),
                      params.signs + 1))
    return found


def mirror_distortion(x: SymmetryInput, params: MirrorParams) -> GeodesicDistortion:
    """The ``GeodesicDistortion`` that ranks candidates and reports maps: ``sources`` seeded sources,
    ``sample`` targets (its distances computed once for all)."""
    return GeodesicDistortion.sampled(x.geodesics, x.spectrum.mass, params.sources, params.sample, params.seed)


@dataclass(frozen=True)
class Search:
    """What the candidates of every hypothesis share: the input, the parameters, the context, the starts
    (``starts``), the distortion that scores them (``mirror_distortion``) and the basis the hypotheses' refined
    maps are compared on (``stop``)."""

    x: SymmetryInput
    params: MirrorParams
    context: SymmetryContext
    begin: list
    distortion: GeodesicDistortion
    stop: int


def coarse_candidates(search: Search, kept: int) -> list[Candidate]:
    """Every start refined to ``coarse_k`` eigenfunctions (``mirror_projection`` keeping ``kept``) on
    ``coarse_sample`` and scored; a start whose sample images agree with an earlier candidate's on most of the
    sample is that candidate again."""
    x, params = search.x, search.params
    spectrum, workers = x.eigenpairs(coarse_size(x, params)), search.context.threads()
    ids = coarse_sample(x, params)
    project = mirror_projection(x, kept)
    found: list[Candidate] = []
    sampled: dict[str, np.ndarray] = {}  # the scored candidates' images of the sample
    for name, T0, first in search.begin:
        T, C = zoomout(spectrum, T0, linear_schedule(first, spectrum.k, params.coarse_step), project, ids, workers)
        same = next((other for other, images in sampled.items() if np.mean(images == T[ids]) > 0.5), None)
        if same is not None:
            found.append(Candidate(name, T, same_as=same))
            continue
        sampled[name] = T[ids]
        T = full_map(spectrum, C, workers)
        orientation = float("nan") if x.shape.F is None else map_orientation(T, x.shape.V, x.shape.F)
        found.append(Candidate(name, T, orientation, search.distortion(T), coverage(T, spectrum.mass),
                               fixed_fraction(T, x.shape.V, spectrum.mass, params.fixed_band * x.scale)))
    return found


def map_energy(x: SymmetryInput, T: np.ndarray, report: MapReport, params: MirrorParams) -> float:
    """``mirror_energy`` of a map from its ``report`` (on a point cloud: infinite where it fixes more than
    ``max_fixed`` of the area, else as if it reversed the orientation everywhere)."""
    cover = coverage(T, x.spectrum.mass)
    if report.orientation is None:
        return mirror_energy(report.distortion, -1.0, cover) if report.fixed_fraction <= params.max_fixed else np.inf
    return mirror_energy(report.distortion, report.orientation, cover)


@dataclass(frozen=True, eq=False)
class Hypothesis:
    """The mirror search under one projection (``kept`` eigenfunctions as blocks): its candidates, the start
    chosen among them, that start's ``refined`` map, its ``report`` and ``energy`` (``map_energy``)."""

    kept: int
    candidates: list
    start: str
    refined: np.ndarray
    report: MapReport
    energy: float

    def as_dict(self) -> dict:
        return {"kept": self.kept, "start": self.start, "energy": self.energy, "accepted": self.report.accepted}


def hypothesis(search: Search, kept: int) -> Hypothesis:
    """Coarse candidates under ``mirror_projection(x, kept)``, the best (``Candidate.energy``; where none
    reverses the orientation the most reversing, to be reported) refined to ``search.stop`` eigenfunctions and
    scored."""
    x, params, context = search.x, search.params, search.context
    context.report(f"candidates (blocks within {kept} eigenfunctions)")
    candidates = coarse_candidates(search, kept)
    best = min((c for c in candidates if c.same_as is None),
               key=lambda c: (c.energy(params.max_fixed), np.nan_to_num(c.orientation, nan=0.0)))
    context.report(f"refinement (k = {search.stop})")
    refined = refine_mirror(x, best.map, params, context, kept, (coarse_size(x, params), search.stop))
    report = mirror_report(x, refined, params, search.distortion)
    return Hypothesis(kept, candidates, best.start, refined, report, map_energy(x, refined, report, params))
