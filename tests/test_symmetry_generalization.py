"""Issue 19: orbits whose threshold the source's own zero never decides, mirror maps that cannot be the
identity (orientation), and the geodesic error curve."""

import numpy as np
import pytest

from gisif.app.cli import main
from gisif.experiments.evaluate import error_curve, evaluate
from gisif.shapes.io import read_shape, read_vts
from gisif.symmetry.inputs import SymmetryContext, SymmetryParams
from gisif.symmetry.mirror import accepted_mirror, coarse_candidates, mirror_energy, starts
from gisif.symmetry.orbits import SOURCE_BASIN, neighbourhood_graph, orbit_threshold, symmetry_orbit
from gisif.analysis.pipeline import analyze
from gisif.synthetic import creature

from .conftest import SYNTHETIC, shared_file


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
    params = SymmetryParams(refine_k=60)
    candidates = coarse_candidates(x, starts(x, np.arange(c.shape.n_vertices), params), params, SymmetryContext(),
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


def test_orbit_threshold_ignores_the_source_zero():
    mirror_and_rest = np.array([0.002, 0.0081, 0.009, 0.0095, 0.011, 0.012])
    assert 0.002 < orbit_threshold(mirror_and_rest, 1e-9) < 0.0081
    exact = np.concatenate([np.full(19, 1e-13), [0.2, 0.21, 0.3]])  # an exact 20-point orbit
    assert 1e-9 < orbit_threshold(exact, 1e-9) < 0.2


def test_error_curve_is_monotone_and_ends_at_the_share_within_a_quarter():
    errors = np.array([0.0, 0.01, 0.04, 0.1, 0.3])
    curve = error_curve(errors)
    assert np.all(np.diff(curve) >= 0) and curve[0] == 0.2 and curve[-1] == 0.8


def test_evaluate_reports_curves_and_map_reports(creature_analysis):
    c, a = creature_analysis
    far = np.flatnonzero(np.linalg.norm(c.shape.V - c.shape.V[c.perms[1]], axis=1) > 0.3)[::5]
    near = np.flatnonzero(np.linalg.norm(c.shape.V - c.shape.V[c.perms[1]], axis=1) < 0.1)[::5]  # by the plane
    pairs = (np.concatenate([far, near]), c.perms[1][np.concatenate([far, near])])
    scores = evaluate(a, c.perms[1:], pairs, sources=5, refine_k=60)
    curve = scores["mirror_error_curve"]
    assert len(curve["radii"]) == len(curve["raw"]) == len(curve["refined"]) == 26
    assert curve["refined"][5] == pytest.approx(scores["mirror_hit_rate"]["refined"])  # r = 0.05
    assert scores["mirror_maps"]["refined"]["accepted"] and scores["mirror_maps"]["refined"]["orientation"] < -0.9
    every = scores["mirror_all_pairs"]
    assert set(every) == {"raw", "refined"} and set(every["refined"]) == {"hit_rate", "mean_error", "error_curve"}
    assert every["refined"]["hit_rate"] >= 0.95 and every["refined"]["mean_error"] < 0.02
    assert every["refined"]["error_curve"][5] == pytest.approx(every["refined"]["hit_rate"])
    protocol = scores["mirror_protocol"]
    assert protocol["hit_radius"] == 0.05 and protocol["unit"] == "sqrt(area)" and protocol["pairs"] == len(pairs[0])
    assert 0 < protocol["counted_pairs"] <= len(far)  # the near-plane pairs count only in mirror_all_pairs


def test_cli_mirror_writes_the_map_reports(tmp_path, capsys):
    out = tmp_path / "m.npz"
    assert main(["mirror", str(SYNTHETIC / "creature.off"), "--refine-k", "60", "--out", str(out)]) == 0
    saved = np.load(out)
    assert saved["refined_orientation"] < -0.9 and bool(saved["refined_accepted"])
    assert 0 <= float(saved["raw_fixed_fraction"]) <= 1 and float(saved["refined_confidence"]) > 0.9
    assert "accepted as a mirror" in capsys.readouterr().out


def test_cli_mirror_says_why_a_map_is_rejected_and_what_to_try():
    from gisif.app.cli.symmetry import mirror_summary
    from gisif.symmetry.metrics import MapReport

    line = mirror_summary(MapReport(0.56, 0.04, 0.08, 0.4, False, "it keeps the orientation (+0.04)"))
    assert "REJECTED" in line and "keeps the orientation" in line and "--refine-k" in line and "--repair" in line


def test_cat_orbits_hold_the_mirror():
    """tosca_cat0: before, every orbit was the source alone (the source's own 0 decided the threshold)."""
    shape = read_shape(shared_file("meshes/tosca_cat0.off"))
    a_ids = read_vts(shared_file("symmetry/tosca_cat0.vts"))
    b_ids = read_vts(shared_file("symmetry/tosca_cat0.sym.vts"))
    a = analyze(shape, eps="auto", select="auto")
    scale = np.sqrt(a.spectrum.area)
    graph = neighbourhood_graph(shape)
    far = np.flatnonzero(np.linalg.norm(shape.V[a_ids] - shape.V[b_ids], axis=1) > 0.15 * scale)[::100]
    for source, mirror in zip(a_ids[far], b_ids[far]):
        orbit = symmetry_orbit(a.sfe, graph, int(source), V=shape.V, basin=SOURCE_BASIN * scale)
        assert np.linalg.norm(shape.V[orbit.ids] - shape.V[mirror], axis=1).min() < 0.05 * scale


def test_orbits_take_the_verified_maps_only_without_an_exact_gap(exact_star):
    """A near symmetry's orbit is the source and its image under the given map; an exact one stays the SFD's."""
    from gisif.shapes.shape import Shape

    c = creature(2)
    rng = np.random.default_rng(0)
    scale = np.linalg.norm(np.ptp(c.shape.V, axis=0))
    noisy = Shape(c.shape.V + 2e-3 * scale * rng.standard_normal(c.shape.V.shape), c.shape.F, name="noisy")
    a = analyze(noisy, k=60, eps="auto", select="auto")
    source = int(np.argmax(np.linalg.norm(c.shape.V[c.perms[1]] - c.shape.V, axis=1)))  # far from the plane
    orbit = a.orbit(source, c.perms[1][None, :])
    assert orbit.by == "maps" and orbit.ids.tolist() == [source, int(c.perms[1][source])]
    assert orbit.confidence[0] == 1.0 and 0 <= orbit.confidence[1] <= 1
    n = exact_star.shape.n_vertices
    wrong = np.roll(np.arange(n), 7)[None, :]
    tip = int(np.argmax(exact_star.shape.V[:, 0]))
    star_orbit = analyze(exact_star.shape, k=60).orbit(tip, wrong)
    assert star_orbit.by == "sfd" and len(star_orbit.ids) == 5  # the exact gap decides; the map is not used


def test_cat_orbits_from_the_verified_mirror_are_the_source_and_its_mirror():
    """tosca_cat0 (no exact gap): with the accepted refined mirror map each orbit is two points, the second
    within 0.05·√area of the true mirror for nearly every far source; the library's orbit is the CLI's."""
    shape = read_shape(shared_file("meshes/tosca_cat0.off"))
    a_ids = read_vts(shared_file("symmetry/tosca_cat0.vts"))
    b_ids = read_vts(shared_file("symmetry/tosca_cat0.sym.vts"))
    a = analyze(shape, eps="auto", select="auto", solve_k=200)
    scale = np.sqrt(a.spectrum.area)
    maps = accepted_mirror(a.mirror_maps())
    assert maps is not None
    far = np.flatnonzero(np.linalg.norm(shape.V[a_ids] - shape.V[b_ids], axis=1) > 0.15 * scale)[::50]
    hits = []
    for source, mirror in zip(a_ids[far], b_ids[far]):
        orbit = a.orbit(int(source))
        assert orbit.by == "maps" and len(orbit.ids) == 2 and orbit.ids[0] == source
        assert np.all((orbit.confidence >= 0) & (orbit.confidence <= 1))
        hits.append(np.linalg.norm(shape.V[orbit.ids[1]] - shape.V[mirror]) < 0.05 * scale)
    assert np.mean(hits) > 0.9  # measured 1.0 (refined hit rate 1.000 on cat0)
    assert a.orbit(int(a_ids[far[0]]), mirror=False).by == "sfd"


def test_library_orbit_is_the_cli_orbit(tmp_path):
    """``Analysis.orbit``, ``gisif orbits`` and ``gisif evaluate`` find the same orbit for a source (issue 28: the
    library used the SFD rule, the CLI the verified mirror map)."""
    import json

    from gisif.shapes.io import write_mesh
    from gisif.shapes.shape import Shape

    c = creature(2)
    rng = np.random.default_rng(0)
    noisy = Shape(c.shape.V + 2e-3 * np.ptp(c.shape.V) * rng.standard_normal(c.shape.V.shape), c.shape.F, "noisy")
    path = tmp_path / "noisy.off"
    write_mesh(path, noisy)
    source = int(np.argmax(np.linalg.norm(c.shape.V[c.perms[1]] - c.shape.V, axis=1)))
    out = tmp_path / "o.json"
    assert main(["orbits", str(path), "--source", str(source), "--k", "60", "--refine-k", "60", "--no-cache",
                 "--out", str(out)]) == 0
    cli = json.loads(out.read_text())["orbits"][0]
    a = analyze(read_shape(path), k=60)
    library = a.orbit(source, params=SymmetryParams(refine_k=60))
    assert library.by == cli["by"] == "maps" and library.ids.tolist() == cli["ids"]
    assert library.ids[1] == c.perms[1][source]
