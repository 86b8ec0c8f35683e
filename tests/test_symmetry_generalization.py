"""Issue 19: orbits whose threshold the source's own zero never decides, mirror maps that cannot be the
identity (orientation), and the geodesic error curve."""

import numpy as np
import pytest

from gisif.app.cli import main
from gisif.experiments.evaluate import error_curve, evaluate
from gisif.shapes.io import read_shape, read_vts
from gisif.symmetry.mirror import (map_orientation, map_report, nearest_involution, orientation_functions, orientation_terms,
                          oriented_involution, refine_mirror_map)
from gisif.symmetry.orbits import SOURCE_BASIN, neighbourhood_graph, orbit_threshold, symmetry_orbit
from gisif.analysis.pipeline import analyze
from gisif.synthetic import creature

from .conftest import SYNTHETIC, shared_file


@pytest.fixture(scope="module")
def creature_analysis():
    c = creature(2)
    return c, analyze(c.shape, k=60, eps="auto", select="auto")


def test_oriented_involution_is_nearest_involution_without_weight_and_flips_antisymmetric_functions():
    rng = np.random.default_rng(0)
    C = rng.standard_normal((6, 6))
    assert np.allclose(oriented_involution(C, np.zeros((6, 0)), np.zeros((6, 0)), 0.0), nearest_involution(C))
    b = rng.standard_normal((6, 2))
    X = oriented_involution(np.eye(6), np.zeros((6, 0)), b, 4.0)
    assert np.allclose(X @ X, np.eye(6)) and np.allclose(X @ b, -b)  # the identity is pushed off


def test_orientation_functions_are_antisymmetric_under_the_mirror(creature_analysis):
    c, a = creature_analysis
    fields, q = orientation_terms(a)
    assert q.shape == (c.shape.n_vertices, fields.shape[1] * (fields.shape[1] - 1) // 2)
    mass = a.spectrum.mass
    norms = np.sqrt(mass @ q**2)
    strong = norms > 1e-6 * norms.max()
    flipped = np.sqrt(mass @ (q + q[c.perms[1]]) ** 2)[strong] / norms[strong]
    kept = np.sqrt(mass @ (q - q[c.perms[1]]) ** 2)[strong] / norms[strong]
    assert np.median(flipped) < 0.2 < 1.5 < np.median(kept)


def test_refinement_from_the_identity_finds_the_mirror_only_with_orientation_terms(creature_analysis):
    c, a = creature_analysis
    identity = np.arange(c.shape.n_vertices)
    fields, q = orientation_terms(a)
    plain = refine_mirror_map(a.spectrum, a.groups, identity)
    oriented = refine_mirror_map(a.spectrum, a.groups, identity, symmetric=fields, antisymmetric=q, weight=4.0)
    assert np.mean(plain == identity) > 0.9 and not map_report(plain, c.shape, a.spectrum.mass)["accepted"]
    assert np.mean(oriented == c.perms[1]) > 0.9
    report = map_report(oriented, c.shape, a.spectrum.mass)
    assert report["accepted"] and report["orientation"] < -0.9 and report["fixed_fraction"] < 0.3


def test_map_orientation_of_a_point_cloud_is_not_defined(creature_analysis):
    c, a = creature_analysis
    from gisif.shapes.shape import Shape

    cloud = Shape(c.shape.V)
    assert map_report(c.perms[1], cloud, a.spectrum.mass)["orientation"] is None
    assert map_orientation(c.perms[1], c.shape.V, c.shape.F) < -0.99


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
    scores = evaluate(a, c.perms[1:], (far, c.perms[1][far]), sources=5, refine_k=60)
    curve = scores["mirror_error_curve"]
    assert len(curve["radii"]) == len(curve["raw"]) == len(curve["refined"]) == 26
    assert curve["refined"][5] == pytest.approx(scores["mirror_hit_rate"]["refined"])  # r = 0.05
    assert scores["mirror_maps"]["refined"]["accepted"] and scores["mirror_maps"]["refined"]["orientation"] < -0.9


def test_cli_mirror_writes_the_map_reports(tmp_path, capsys):
    out = tmp_path / "m.npz"
    assert main(["mirror", str(SYNTHETIC / "creature.off"), "--refine-k", "60", "--out", str(out)]) == 0
    saved = np.load(out)
    assert saved["refined_orientation"] < -0.9 and bool(saved["refined_accepted"])
    assert 0 <= float(saved["raw_fixed_fraction"]) <= 1
    assert "accepted as a mirror" in capsys.readouterr().out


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
    within 0.05·√area of the true mirror for nearly every far source."""
    from gisif.symmetry.mirror import accepted_mirror, mirror_maps

    shape = read_shape(shared_file("meshes/tosca_cat0.off"))
    a_ids = read_vts(shared_file("symmetry/tosca_cat0.vts"))
    b_ids = read_vts(shared_file("symmetry/tosca_cat0.sym.vts"))
    a = analyze(shape, eps="auto", select="auto")
    scale = np.sqrt(a.spectrum.area)
    maps = accepted_mirror(mirror_maps(a)[1], shape, a.spectrum.mass)
    assert maps is not None
    far = np.flatnonzero(np.linalg.norm(shape.V[a_ids] - shape.V[b_ids], axis=1) > 0.15 * scale)[::50]
    hits = []
    for source, mirror in zip(a_ids[far], b_ids[far]):
        orbit = a.orbit(int(source), maps)
        assert orbit.by == "maps" and len(orbit.ids) == 2 and orbit.ids[0] == source
        assert np.all((orbit.confidence >= 0) & (orbit.confidence <= 1))
        hits.append(np.linalg.norm(shape.V[orbit.ids[1]] - shape.V[mirror]) < 0.05 * scale)
    assert np.mean(hits) > 0.9  # measured 1.0 (refined hit rate 1.000 on cat0)
