"""gisif.symmetry.mirror: the mirror search, its candidates, refinement and reports."""

import numpy as np
import pytest

from gisif.analysis.pipeline import analyze
from gisif.experiments.evaluate import mirror_hit_rates
from gisif.invariants.selfmap import sfd_self_map
from gisif.shapes.geodesics import GeodesicDistances
from gisif.shapes.io import read_shape, read_vts
from gisif.symmetry.inputs import SymmetryContext
from gisif.symmetry.mirror import accepted_mirror, mirror_maps, refine_mirror
from gisif.symmetry.mirror.candidates import Search, coarse_candidates, mirror_distortion, mirror_energy, starts
from gisif.symmetry.mirror.report import mirror_report
from gisif.symmetry.params import SymmetryParams
from gisif.synthetic import creature

from ..conftest import shared_file


def test_mirror_report_says_why_a_map_is_rejected(mirrored):
    c, x = mirrored
    params = SymmetryParams().mirror
    good, bad = mirror_report(x, c.perms[1], params), mirror_report(x, c.perms[0], params)
    assert good.accepted and good.reason == "" and good.orientation < -0.99 and good.confidence > 0.99
    assert not bad.accepted and "keeps the orientation" in bad.reason and "fixes 100%" in bad.reason
    partly = c.perms[1].copy()
    front = c.shape.V[:, 0] > np.quantile(c.shape.V[:, 0], 0.75)
    partly[front] = np.flatnonzero(front)  # the identity on a quarter of the vertices, the mirror elsewhere
    partial = mirror_report(x, partly, params)
    assert -0.5 < partial.orientation < -0.1  # well inside (−0.75, 0): the decision below is no rounding's
    assert not partial.accepted and "reverses only part of" in partial.reason
    assert set(good.as_dict()) == {"fixed_fraction", "orientation", "distortion", "confidence", "accepted", "reason",
                                   "involution", "tear", "residual", "probability"}
    assert good.involution == 1.0 and good.tear == 0.0 and good.residual < 1e-6 and good.probability > 0.9


@pytest.fixture(scope="module")
def creature_analysis():
    c = creature(2)
    return c, analyze(c.shape, k=60, eps="auto", select="auto")


def test_a_wrong_sfd_start_is_not_the_only_start(creature_analysis):
    """The SFD map replaced by the identity (the worst start: an involution that keeps the orientation): a sign
    pattern's start still converges to the mirror, and the choice by energy (distortion per reversed orientation
    and coverage) keeps it."""
    c, a = creature_analysis
    x = a.symmetry_input(60)
    params = SymmetryParams(refine_k=60).mirror
    begin = starts(x, np.arange(c.shape.n_vertices), params)
    candidates = coarse_candidates(Search(x, params, SymmetryContext(), begin, mirror_distortion(x, params), 60),
                                   params.kept[0])
    scored = [cand for cand in candidates if cand.same_as is None]
    assert scored[0].start == "sfd" and scored[0].energy(0.3) == np.inf  # the identity keeps the orientation
    best = min(scored, key=lambda cand: cand.energy(0.3))
    assert best.start != "sfd" and np.mean(best.map == c.perms[1]) > 0.9 and best.orientation < -0.9
    assert mirror_energy(0.01, -0.5, 1.0) > mirror_energy(0.01, -1.0, 1.0) and mirror_energy(0.0, 0.1, 1.0) == np.inf


def test_mirror_maps_report_their_candidates_and_why_a_map_is_rejected(creature_analysis):
    c, a = creature_analysis
    found = a.mirror_maps(SymmetryParams(refine_k=60))
    assert found is a.mirror_maps(SymmetryParams(refine_k=60))  # computed once
    assert np.mean(found.refined == c.perms[1]) > 0.95 and found.reports["refined"].accepted
    assert len(found.candidates) == len(SymmetryParams().kept) * (1 + SymmetryParams().candidates)
    assert {h["kept"] for h in found.hypotheses} == set(SymmetryParams().kept) and found.kept in SymmetryParams().kept
    assert found.chosen in {cand["start"] for cand in found.candidates if cand["same_as"] is None}
    assert accepted_mirror(found).shape == (1, c.shape.n_vertices)


def test_mirror_maps_of_a_point_cloud_tell_the_mirror_from_the_identity_by_the_fixed_area():
    from gisif.shapes.shape import Shape

    c = creature(2)
    a = analyze(Shape(c.shape.V, None, "cloud"), k=40, solve_k=60)
    found = a.mirror_maps(SymmetryParams(refine_k=60))
    near = np.linalg.norm(c.shape.V[found.refined] - c.shape.V[c.perms[1]], axis=1) < 0.05 * np.sqrt(a.spectrum.area)
    assert np.mean(near) > 0.9 and found.reports["refined"].orientation is None and found.reports["refined"].accepted


def test_refined_mirror_map_of_the_exact_creature():
    c = creature(2)
    a = analyze(c.shape)
    raw = sfd_self_map(a.sfe, c.shape.V, 0.1 * np.sqrt(a.spectrum.area))
    refined = refine_mirror(a.symmetry_input(100), raw, SymmetryParams(refine_k=100))
    geodesics = GeodesicDistances(c.shape)
    far = np.flatnonzero(np.linalg.norm(c.shape.V - c.shape.V[c.perms[1]], axis=1) > 0.3)[::5]
    rates = mirror_hit_rates({"raw": raw, "refined": refined}, far, c.perms[1][far], geodesics, a.spectrum.area)
    assert rates["refined"] >= 0.95
    assert np.mean(refined[refined] == np.arange(len(refined))) > 0.8  # close to an involution


def test_mirror_maps_use_the_eigenpairs_solved_with_the_analysis():
    c = creature(2)
    a = analyze(c.shape, k=40, solve_k=60)
    assert a.symmetry_input(30).spectrum.k == 60 and a.symmetry_input(60).spectrum is a.extended
    stages = []
    found = mirror_maps(a.symmetry_input(60), SymmetryParams(refine_k=60), SymmetryContext(stages.append))
    assert np.mean(found.refined == c.perms[1]) > 0.95 and found.raw.shape == found.refined.shape
    assert stages[0] == "raw mirror map" and stages[1].startswith("candidates") and "refinement (k = 60)" in stages
    assert not any("spectrum" in stage for stage in stages)  # no solve among them


def test_refinement_of_a_mesh_larger_than_the_sample():
    c = creature(2)
    x = analyze(c.shape, k=40, solve_k=60).symmetry_input(60)
    full = mirror_maps(x, SymmetryParams(refine_k=60, sample=2000, fine_sample=2000)).refined
    sampled = mirror_maps(x, SymmetryParams(refine_k=60, sample=600, fine_sample=600)).refined  # 600 of 1442 vertices
    assert np.mean(sampled == c.perms[1]) > 0.95 and np.mean(full == c.perms[1]) > 0.99


@pytest.mark.slow
def test_faust_refined_mirror_map():
    """FAUST 044: 0.736 before the involution constraint and the 200-eigenpair GPS refinement, now ≥ 0.95."""
    from gisif.analysis.pipeline import regroup

    shape = read_shape(shared_file("meshes/faust_044.off"))
    a = read_vts(shared_file("symmetry/faust_044.vts"))[::10]
    b = read_vts(shared_file("symmetry/faust_044.sym.vts"))[::10]
    auto = regroup(analyze(shape, eps=0.1, select="first"), eps="auto", select="auto")
    raw, refined = auto.mirror()
    rates = mirror_hit_rates({"raw": raw, "refined": refined}, a, b, GeodesicDistances(shape), auto.spectrum.area)
    assert rates["refined"] >= 0.95 > rates["raw"]
