"""gisif.experiments.evaluate: orbit, segmentation and mirror scores against exact and real ground truth."""

import numpy as np
import pytest

from gisif.analysis.pipeline import analyze
from gisif.experiments.evaluate import (
    error_curve,
    evaluate,
    invariance_errors,
    isometric_distortions,
    local_stretch,
    pair_maps,
    segmentation_symmetry,
)
from gisif.shapes.geodesics import GeodesicDistances
from gisif.shapes.io import read_shape, read_vts
from gisif.synthetic import creature, octopus, wheel

from .conftest import shared_file

SETTINGS = pytest.mark.parametrize("settings", [{}, {"eps": "auto", "select": "auto"}], ids=["paper", "auto"])


@SETTINGS
@pytest.mark.parametrize("make", [lambda: wheel(1), lambda: octopus(2)], ids=["wheel", "octopus"])
def test_orbit_scores_over_random_sources(make, settings):
    symmetric = make()
    a = analyze(symmetric.shape, **settings)
    scores = evaluate(a, symmetric.perms, sources=50, seed=1)
    assert scores["orbit_precision"] >= 0.95 and scores["orbit_recall"] >= 0.95
    assert scores["invariance"]["max"] < 1e-8
    assert scores["segmentation_symmetry"] == 1.0


def test_segmentation_symmetry_counts_only_vertices_with_a_known_partner():
    labels = np.array([0, 0, 1, 2])
    T = np.array([[1, 0, 2, 3]])  # 2 and 3 have no known partner: the map keeps them
    assert segmentation_symmetry(labels, T) == 1.0
    assert segmentation_symmetry(labels, T, np.array([True, True, False, False])) == 1.0
    assert segmentation_symmetry(np.array([0, 1, 1, 2]), T, np.array([True, True, False, False])) == 0.0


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


@pytest.fixture(scope="module")
def creature_analysis():
    c = creature(2)
    return c, analyze(c.shape, k=60, eps="auto", select="auto")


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
