"""``mirror_maps``: the mirror search as a list of steps of one signature, ``step(state) -> state``.

A reflection's functional map is an orthogonal involution, block diagonal along the eigenvalue groups of the low
eigenfunctions (``gisif.symmetry.mirror.involution``). ``MIRROR_STEPS``:

1. ``raw_step``: each vertex's best SFD match outside its neighbourhood (``raw_mirror``);
2. ``start_step``: the raw map and the ``candidates`` most plausible sign patterns of the first ``signs``
   eigenfunctions (``gisif.symmetry.maps.signs``);
3. ``hypothesis_step``: per ``MirrorParams.kept`` (how many low eigenfunctions the projection keeps as blocks: how
   far a near symmetry keeps the eigenspaces differs between shapes) every start refined by ZoomOut to
   ``coarse_k`` eigenfunctions on a vertex sample, starts that converge to the same map counted once; the least
   distorting (``GeodesicDistortion``) per unit of reversed orientation and covered area (``mirror_energy``)
   refined on to the groups' basis (``decision_size``) and scored;
4. ``final_step``: the hypothesis of least energy refined on to ``refine_k`` eigenfunctions (``refine_mirror``);
5. ``report_step``: both maps reported (``mirror_report``: accepted as a mirror or why not).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from ..inputs import SymmetryContext, SymmetryInput, checked_input
from ..params import MirrorParams, SymmetryParams
from .candidates import Hypothesis, Search, hypothesis, mirror_distortion, raw_mirror, starts
from .refinement import coarse_size, mirror_settings, refine_mirror
from .report import MapReport, MirrorMaps, mirror_report


@dataclass(frozen=True)
class MirrorState:
    """What the steps have found so far (each step fills in its part)."""

    search: Search
    raw: np.ndarray | None = None
    hypotheses: tuple[Hypothesis, ...] = ()
    refined: np.ndarray | None = None
    report: MapReport | None = None
    reports: dict | None = None


def decision_size(x: SymmetryInput, params: MirrorParams) -> int:
    """The basis on which the hypotheses' refined maps are compared: the groups' basis (the analysis's ``k``,
    about), within ``coarse_k`` … ``refine_k``; the chosen one alone is refined on to ``refine_k``."""
    top = x.eigenpairs(params.refine_k).k
    return int(min(top, max(x.basis, coarse_size(x, params))))


def raw_step(state: MirrorState) -> MirrorState:
    state.search.context.report("raw mirror map")
    return dataclasses.replace(state, raw=raw_mirror(state.search.x))


def start_step(state: MirrorState) -> MirrorState:
    search = state.search
    begin = starts(search.x, state.raw, search.params, search.context.threads())
    return dataclasses.replace(state, search=dataclasses.replace(search, begin=begin))


def hypothesis_step(state: MirrorState) -> MirrorState:
    state = dataclasses.replace(state, hypotheses=tuple(hypothesis(state.search, kept)
                                                        for kept in state.search.params.kept))
    best = best_hypothesis(state)
    return dataclasses.replace(state, refined=best.refined, report=best.report)


def best_hypothesis(state: MirrorState) -> Hypothesis:
    """The hypothesis of least energy (of equal energy the first)."""
    return min(state.hypotheses, key=lambda h: h.energy)


def final_step(state: MirrorState) -> MirrorState:
    search = state.search
    x, params = search.x, search.params
    top = x.eigenpairs(params.refine_k).k
    if top <= search.stop:
        return state
    search.context.report(f"refinement (k = {top})")
    best = best_hypothesis(state)
    refined = refine_mirror(x, state.refined, params, search.context, best.kept, (search.stop, top))
    return dataclasses.replace(state, refined=refined, report=mirror_report(x, refined, params, search.distortion))


def report_step(state: MirrorState) -> MirrorState:
    search = state.search
    raw = mirror_report(search.x, state.raw, search.params, search.distortion)
    return dataclasses.replace(state, reports={"raw": raw, "refined": state.report})


#: The mirror search's steps, in order.
MIRROR_STEPS = (raw_step, start_step, hypothesis_step, final_step, report_step)


def mirror_maps(x: SymmetryInput, params: SymmetryParams | MirrorParams | None = None,
                context: SymmetryContext | None = None) -> MirrorMaps:
    """The raw mirror map (SFD matches beyond ``EXCLUDE``·√area), its refinement, and their reports.

    Parameters
    ----------
    x : SymmetryInput
        ``gisif.Analysis.symmetry_input(refine_k)`` makes one with the eigenpairs the refinement needs.
    params : SymmetryParams or MirrorParams, optional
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
    x = checked_input(x)
    params, context = mirror_settings(params, context)
    search = Search(x, params, context, [], mirror_distortion(x, params), decision_size(x, params))
    state = MirrorState(search)
    for step in MIRROR_STEPS:
        state = step(state)
    best = best_hypothesis(state)
    return MirrorMaps(state.raw, state.refined, state.reports,
                      [c.as_dict(params.max_fixed) for h in state.hypotheses for c in h.candidates],
                      best.start, best.kept, [h.as_dict() for h in state.hypotheses], params.refine_k)
