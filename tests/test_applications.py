"""Orbits, segmentation, mirror maps and their scores against exact and real ground truth."""

import json

import numpy as np
import pytest

from gisif.analysis.pipeline import analyze
from gisif.app.cli import main
from gisif.errors import ParameterError
from gisif.experiments.evaluate import (evaluate, invariance_errors, isometric_distortions, local_stretch,
                                        mirror_hit_rates, orbit_precision_recall, pair_maps, segmentation_symmetry)
from gisif.invariants.selfmap import sfd_self_map
from gisif.shapes.geodesics import GeodesicDistances
from gisif.shapes.io import read_shape, read_vts
from gisif.spectral.operators import laplace_beltrami
from gisif.symmetry.fmaps import nearest_involution
from gisif.symmetry.inputs import SymmetryContext, SymmetryParams
from gisif.symmetry.mirror import mirror_maps, refine_mirror
from gisif.symmetry.orbits import local_minima, neighbourhood_graph, orbit_threshold, symmetry_orbit
from gisif.symmetry.segmentation import segment, segment_analysis, smooth_embedding
from gisif.synthetic import creature, octopus, wheel

from .conftest import SYNTHETIC, shared_file


def orbit_sizes(symmetric, source):
    return len(set(symmetric.perms[:, source].tolist()))


SETTINGS = pytest.mark.parametrize("settings", [{}, {"eps": "auto", "select": "auto"}], ids=["paper", "auto"])


@SETTINGS  # the library's defaults are the paper's; orbits, segment, mirror and evaluate default to auto
def test_star_orbits_of_sizes_5_10_20_20(exact_star, settings):
    a = analyze(exact_star.shape, **settings)
    graph = neighbourhood_graph(exact_star.shape)
    sizes = np.array([orbit_sizes(exact_star, i) for i in range(exact_star.shape.n_vertices)])
    V = exact_star.shape.V
    tip = int(np.argmax(V[:, 0]))  # an arm tip on the rim
    on_mirror = int(np.flatnonzero((sizes == 10))[0])
    generic = np.flatnonzero(sizes == 20)
    sources = [tip, on_mirror, int(generic[0]), int(generic[len(generic) // 2])]
    geodesics = GeodesicDistances(exact_star.shape)
    found_sizes = []
    for s in sources:
        orbit = symmetry_orbit(a.sfe, graph, s)
        found_sizes.append(len(orbit.ids))
        p, r = orbit_precision_recall(orbit.ids, exact_star.perms[:, s], geodesics, a.spectrum.area)
        assert (p, r) == (1.0, 1.0)
        assert set(orbit.ids.tolist()) == set(exact_star.perms[:, s].tolist())
        assert orbit.confidence.min() > 0.99
    assert found_sizes == [5, 10, 20, 20]


@SETTINGS
@pytest.mark.parametrize("make", [lambda: wheel(1), lambda: octopus(2)], ids=["wheel", "octopus"])
def test_orbit_scores_over_random_sources(make, settings):
    symmetric = make()
    a = analyze(symmetric.shape, **settings)
    scores = evaluate(a, symmetric.perms, sources=50, seed=1)
    assert scores["orbit_precision"] >= 0.95 and scores["orbit_recall"] >= 0.95
    assert scores["invariance"]["max"] < 1e-8
    assert scores["segmentation_symmetry"] == 1.0


def test_local_minima_and_threshold():
    from gisif.shapes.shape import Shape

    line = Shape(np.column_stack([np.arange(5.0), np.zeros(5), np.zeros(5)]))
    graph = neighbourhood_graph(line, k=2)
    assert local_minima(np.array([0.0, 1, 2, 1, 0.5]), graph).tolist() == [0, 4]
    assert orbit_threshold(np.array([0.0]), 1e-9) == 1e-9


def test_segmentation_is_symmetric_and_seeded(exact_star):
    a = analyze(exact_star.shape)
    labels = segment(a.sfe, 6, seed=3)
    assert np.array_equal(labels, segment(a.sfe, 6, seed=3))
    assert segmentation_symmetry(labels, exact_star.perms) == 1.0
    assert len(np.unique(labels)) == 6


def test_smoothing_keeps_invariance_and_constants(exact_star):
    a = analyze(exact_star.shape)
    L, s = laplace_beltrami(exact_star.shape)
    smooth = smooth_embedding(a.sfe, L, s, 0.05 * np.sqrt(a.spectrum.area))
    assert invariance_errors(smooth, s, exact_star.perms).max() < 1e-8  # diffusion commutes with the symmetries
    assert np.abs(smooth - a.sfe).max() > 1e-3  # and does change the fields
    assert np.allclose(smooth_embedding(np.ones((len(s), 1)), L, s, 0.3), 1.0)
    labels = segment_analysis(a, 6, seed=3)
    assert segmentation_symmetry(labels, exact_star.perms) == 1.0
    assert np.array_equal(segment_analysis(a, 6, seed=3, smoothing=0), segment(a.sfe, 6, seed=3))
    with pytest.raises(ParameterError, match="smoothing"):
        segment_analysis(a, 6, smoothing=-0.1)


def test_segmentation_symmetry_counts_only_vertices_with_a_known_partner():
    labels = np.array([0, 0, 1, 2])
    T = np.array([[1, 0, 2, 3]])  # 2 and 3 have no known partner: the map keeps them
    assert segmentation_symmetry(labels, T) == 1.0
    assert segmentation_symmetry(labels, T, np.array([True, True, False, False])) == 1.0
    assert segmentation_symmetry(np.array([0, 1, 1, 2]), T, np.array([True, True, False, False])) == 0.0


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


def test_evaluate_with_pairs_scores_mirror_hit_rate_and_distortion():
    c = creature(2)
    far = np.flatnonzero(np.linalg.norm(c.shape.V - c.shape.V[c.perms[1]], axis=1) > 0.3)[::3]
    scores = evaluate(analyze(c.shape), c.perms[1:], (far, c.perms[1][far]), sources=5, refine_k=80)
    assert scores["mirror_hit_rate"]["refined"] >= 0.95
    assert scores["orbit_precision"] == scores["orbit_recall"] == 1.0  # the orbit of p under {id, T} holds p
    distortion = scores["mirror_distortion"]
    assert distortion["ground_truth"] < 1e-3  # an exact isometry
    assert distortion["refined"] < 0.01 and distortion["refined"] <= distortion["raw"]


def test_distortion_and_stretch_tell_an_isometry_from_a_scrambled_map():
    c = creature(2)
    geodesics = GeodesicDistances(c.shape)
    n = c.shape.n_vertices
    scrambled = np.random.default_rng(0).permutation(n)
    ids = np.arange(0, n, 40)
    d = isometric_distortions({"mirror": c.perms[1], "scrambled": scrambled}, ids[:10], ids, geodesics, 1.0)
    assert d["mirror"] < 1e-3 < 0.1 < d["scrambled"]
    smooth, rough = (local_stretch(T, ids, c.shape, geodesics) for T in (c.perms[1], scrambled))
    assert np.all(np.abs(smooth - 1) < 0.15) and np.median(rough) > 5  # the uv grid splits quads one way
    only_even = np.arange(n) % 2 == 0
    assert np.isfinite(local_stretch(c.perms[1], ids, c.shape, geodesics, only_even)).all()


def test_nearest_involution_is_the_closest_symmetric_orthogonal_matrix():
    rng = np.random.default_rng(0)
    X = np.zeros((6, 6))
    X[:2, :2], X[2:, 2:] = rng.standard_normal((2, 2)), rng.standard_normal((4, 4))
    C = nearest_involution(X)
    assert np.allclose(C @ C, np.eye(6)) and np.allclose(C, C.T)
    assert np.allclose(C[:2, 2:], 0)  # block-diagonal stays block-diagonal
    for _ in range(200):  # no random involution (Q diag(±1) Qᵀ with the same blocks) is closer
        Y = np.zeros((6, 6))
        for a, b in ((0, 2), (2, 6)):
            Q = np.linalg.qr(rng.standard_normal((b - a, b - a)))[0]
            Y[a:b, a:b] = (Q * rng.choice([-1.0, 1.0], b - a)) @ Q.T
        assert np.linalg.norm(X - C) <= np.linalg.norm(X - Y) + 1e-12


def test_pair_maps_and_invariance():
    T = pair_maps(np.array([0, 1]), np.array([3, 2]), 5)
    assert T.tolist() == [[3, 2, 1, 0, 4]]
    f = np.array([[1.0], [2.0], [2.0], [1.0], [7.0]])
    assert invariance_errors(f, np.ones(5), T).max() == 0.0


@pytest.mark.slow
@pytest.mark.parametrize("name", ["tosca_cat0", "tosca_dog0", "tosca_horse0"])
def test_shared_tosca_scores(name):
    shape = read_shape(shared_file(f"meshes/{name}.off"))
    pairs = (read_vts(shared_file(f"symmetry/{name}.vts")), read_vts(shared_file(f"symmetry/{name}.sym.vts")))
    a = analyze(shape)
    keep = slice(None, None, 10)  # every 10th pair keeps the test short
    scores = evaluate(a, pair_maps(*pairs, shape.n_vertices), (pairs[0][keep], pairs[1][keep]), sources=10)
    assert scores["mirror_hit_rate"]["refined"] >= 0.95
    assert scores["segmentation_symmetry"] >= 0.95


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


def test_cli_orbits_segment_mirror_evaluate(tmp_path, capsys):
    star_file = str(SYNTHETIC / "star.off")
    out = tmp_path / "o.json"
    assert main(["orbits", star_file, "--source", "100", "--source", "0", "--out", str(out)]) == 0
    orbits = json.loads(out.read_text())["orbits"]
    assert [len(o["ids"]) for o in orbits] == [20, 2] and orbits[0]["threshold"] > 0
    assert main(["segment", star_file, "--clusters", "4", "--out", str(tmp_path)]) == 0
    assert np.load(tmp_path / "star.segments.npz")["labels"].shape == (1982,)
    assert main(["mirror", str(SYNTHETIC / "creature.off"), "--refine-k", "80", "--out", str(tmp_path / "m.npz")]) == 0
    assert np.load(tmp_path / "m.npz")["refined"].shape == (1442,)
    assert main(["mirror", str(SYNTHETIC / "creature.off"), "--refine-k", "3", "--out", str(tmp_path / "n.npz")]) == 2
    assert not (tmp_path / "n.npz").exists()
    assert main(["evaluate", star_file, "--symmetry", str(SYNTHETIC / "star.off.symmetry.npz"), "--sources", "5",
                 "--out", str(tmp_path / "e.json")]) == 0
    scores = json.loads((tmp_path / "e.json").read_text())
    assert scores["orbit_precision"] == 1.0 and scores["invariance"]["max"] < 1e-8
    assert main(["orbits", star_file, "--source", "99999", "--out", str(tmp_path / "x.json")]) == 2
    with pytest.raises(SystemExit) as stop:
        main(["segment", star_file, "--clusters", "4", "--smoothing", "-1", "--out", str(tmp_path / "bad")])
    assert stop.value.code == 2 and not (tmp_path / "bad").exists()
