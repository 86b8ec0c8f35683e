"""The pieces under gisif.symmetry: its input value and parameters, functional maps and their projections,
point maps, the refinement driver, the map metrics, the sign-pattern starts and the group-table algebra."""

import numpy as np
import pytest

import gisif
from gisif.errors import ParameterError
from gisif.symmetry.fmaps import (block_orthogonal, functional_map, group_blocks, nearest_involution,
                                  nearest_orthogonal, symmetry_functional_map)
from gisif.symmetry.inputs import SymmetryContext, SymmetryInput, SymmetryParams, as_input
from gisif.symmetry.metrics import (DiffusionProbe, GeodesicDistortion, confidence, coverage, eigenspace_residual,
                                    fixed_fraction, fixed_vertices, map_orientation, mirror_report)
from gisif.symmetry.pointmaps import EXHAUSTIVE_POINTS, KD_TREE_DIMENSIONS, nearest, nearest_rows, point_map
from gisif.symmetry.refine import full_map, growing_schedule, refine
from gisif.symmetry.signs import pattern_map, plausible_patterns, sign_patterns
from gisif.symmetry.table import composition_distances, consistent_elements, generated
from gisif.synthetic import creature, star


@pytest.fixture(scope="module")
def mirrored():
    c = creature(2)
    a = gisif.analyze(c.shape, k=40, solve_k=60)
    return c, a.symmetry_input(60)


def test_input_holds_the_solved_eigenpairs_and_checks_its_parts(mirrored):
    c, x = mirrored
    assert x.spectrum.k == 60 and x.basis <= 40 and x.n == c.shape.n_vertices
    assert np.isclose(x.scale, np.sqrt(x.area))
    assert x.eigenpairs(20).k == 20 and x.eigenpairs(500).k == 60
    assert x.graph is x.graph and x.geodesics is x.geodesics  # built once
    with pytest.raises(ParameterError, match="one row per vertex"):
        SymmetryInput(c.shape, x.spectrum, x.groups, x.sfe[:10])
    with pytest.raises(ParameterError, match="groups"):
        SymmetryInput(c.shape, x.spectrum, np.array([[0, 100]]), x.sfe)
    assert as_input(x, 200) is x
    with pytest.raises(ParameterError, match="SymmetryInput"):
        as_input("shape.off", 200)


def test_an_analysis_solves_the_refinement_eigenpairs_once():
    c = creature(1)
    one = gisif.analyze(c.shape, k=20, solve_k=50)
    assert one.extended.k == 50 and one.spectrum.k == 20
    assert one.symmetry_input(50).spectrum is one.extended  # no second solve
    two = gisif.analyze(c.shape, k=20)
    assert np.array_equal(one.groups, two.groups)  # the analysis itself is unchanged
    assert two.symmetry_input(50).spectrum.k == 50  # a second solve where it was not asked for
    with pytest.raises(ParameterError, match="solve_k"):
        gisif.analyze(c.shape, k=20, solve_k=0)


def test_params_are_validated_and_replaced():
    p = SymmetryParams()
    assert p.replace(seed=3).seed == 3 and p.to_json()["heat_times"] == list(p.heat_times)
    for bad in ({"refine_k": 4}, {"candidates": 0}, {"search_growth": 1.0}, {"max_fixed": -0.1}, {"seed": -1},
                {"max_order": 1.5}):
        with pytest.raises(ParameterError, match=next(iter(bad))):
            SymmetryParams(**bad)
    with pytest.raises(ParameterError, match="unknown"):
        p.replace(refinek=3)


def test_context_reports_and_counts_threads():
    stages = []
    context = SymmetryContext(progress=stages.append, workers=3)
    context.report("a")
    assert stages == ["a"] and context.threads() == 3 and SymmetryContext().threads() >= 1


def test_projections_give_the_nearest_matrices_of_their_kind():
    rng = np.random.default_rng(0)
    C = rng.standard_normal((6, 6))
    Q = nearest_orthogonal(C)
    X = nearest_involution(C)
    assert np.allclose(Q @ Q.T, np.eye(6)) and np.allclose(X @ X, np.eye(6)) and np.allclose(X, X.T)
    for _ in range(100):  # no random orthogonal matrix is closer than Procrustes' answer
        R = np.linalg.qr(rng.standard_normal((6, 6)))[0]
        assert np.linalg.norm(C - Q) <= np.linalg.norm(C - R) + 1e-12
    groups = np.array([[0, 1], [1, 3], [3, 6]])
    assert group_blocks(groups, 6, 3) == [(0, 1), (1, 3), (3, 6)]
    B = block_orthogonal(C, groups, 6)
    assert np.allclose(B[:3, 3:], 0) and np.allclose(B[3:, 3:] @ B[3:, 3:].T, np.eye(3))


def test_functional_map_of_an_exact_symmetry_on_a_sample_is_the_same(mirrored):
    c, x = mirrored
    T = c.perms[1]
    full = functional_map(x.spectrum, T, 20)
    sampled = functional_map(x.spectrum, T, 20, np.arange(0, x.n, 3))
    assert np.allclose(full, sampled, atol=1e-8)
    C = symmetry_functional_map(x.spectrum, x.groups, T, x.basis, 30)
    assert np.allclose(x.spectrum.eigenvectors[T, :x.basis], x.spectrum.eigenvectors[:, :x.basis] @ C, atol=1e-6)


def test_nearest_orthogonal_falls_back_to_the_qr_svd(monkeypatch):
    import scipy.linalg

    from gisif.symmetry import fmaps

    svd, drivers = scipy.linalg.svd, []

    def divide_and_conquer_fails(C, lapack_driver="gesdd"):
        drivers.append(lapack_driver)
        if lapack_driver == "gesdd":
            raise np.linalg.LinAlgError("SVD did not converge")
        return svd(C, lapack_driver=lapack_driver)

    monkeypatch.setattr(scipy.linalg, "svd", divide_and_conquer_fails)
    C = np.diag([1.0, 1e-17, 2.0])  # nearly singular, like the fits that made gesdd fail
    Q = fmaps.nearest_orthogonal(C)
    assert drivers == ["gesdd", "gesvd"] and np.allclose(Q @ Q.T, np.eye(3))


def test_nearest_neighbours_agree_in_every_dimension_and_on_both_paths():
    from scipy.spatial import cKDTree

    rng = np.random.default_rng(1)
    for d in (3, KD_TREE_DIMENSIONS + 5):
        points, queries = rng.standard_normal((800, d)), rng.standard_normal((300, d))
        truth = cKDTree(points).query(queries)[1]
        assert np.array_equal(nearest(queries, points), truth)
        assert np.array_equal(nearest_rows(queries, points, block=64), truth)
        assert np.array_equal(nearest_rows(queries, points, block=1000), truth)
    many = rng.standard_normal((EXHAUSTIVE_POINTS + 1, 3))  # the k-d tree's path
    queries = rng.standard_normal((50, 3))
    assert np.array_equal(nearest(queries, many), nearest_rows(queries, many))


def test_point_map_and_refinement_keep_an_exact_mirror(mirrored):
    c, x = mirrored
    T = c.perms[1]
    C = functional_map(x.spectrum, T, 30)
    assert np.mean(point_map(x.spectrum, C) == T) > 0.99
    start = T.copy()
    start[::7] = np.arange(x.n)[::7]  # a seventh of the vertices left in place
    ids = np.arange(0, x.n, 2)
    sizes = growing_schedule(8, 30, 1.25)
    assert sizes[0] == 8 and sizes[-1] == 30 and all(b > a for a, b in zip(sizes, sizes[1:]))
    _, C = refine(x.spectrum, start, sizes, nearest_involution, ids)
    assert np.mean(full_map(x.spectrum, C) == T) > 0.95


def test_metrics_tell_the_mirror_from_the_identity_and_a_random_map(mirrored):
    c, x = mirrored
    V, F, mass = c.shape.V, c.shape.F, x.spectrum.mass
    identity, mirror = c.perms
    scrambled = np.random.default_rng(0).permutation(x.n)
    assert map_orientation(mirror, V, F) == pytest.approx(-1) and map_orientation(identity, V, F) == pytest.approx(1)
    assert fixed_fraction(identity, V, mass, 0.01) == 1.0 and fixed_fraction(mirror, V, mass, 0.01) < 0.2
    assert len(fixed_vertices(identity, V, 1e-9)) == x.n
    assert coverage(mirror, mass) == pytest.approx(1) and coverage(np.zeros(x.n, int), mass) < 0.01
    assert eigenspace_residual(x.spectrum, x.groups, mirror, 30) < 1e-8 < 0.5 < eigenspace_residual(
        x.spectrum, x.groups, scrambled, 30)
    measure = GeodesicDistortion.sampled(x.geodesics, mass, sources=4, targets=300)
    assert measure(mirror) < 1e-3 < 0.1 < measure(scrambled)
    assert confidence(np.array([measure(mirror)]), measure.random_map())[0] > 0.99
    probe = DiffusionProbe(x.spectrum)
    assert probe.distance(mirror, mirror) == 0 and probe.distance(identity, mirror) > 0.3


def test_mirror_report_says_why_a_map_is_rejected(mirrored):
    c, x = mirrored
    params = SymmetryParams()
    good, bad = mirror_report(x, c.perms[1], params), mirror_report(x, c.perms[0], params)
    assert good.accepted and good.reason == "" and good.orientation < -0.99 and good.confidence > 0.99
    assert not bad.accepted and "keeps the orientation" in bad.reason and "fixes 100%" in bad.reason
    partly = c.perms[1].copy()
    front = c.shape.V[:, 0] > np.quantile(c.shape.V[:, 0], 0.75)
    partly[front] = np.flatnonzero(front)  # the identity on a quarter of the vertices, the mirror elsewhere
    partial = mirror_report(x, partly, params)
    assert -0.5 < partial.orientation < -0.1  # well inside (−0.75, 0): the decision below is no rounding's
    assert not partial.accepted and "reverses only part of" in partial.reason
    assert set(good.as_dict()) == {"fixed_fraction", "orientation", "distortion", "confidence", "accepted", "reason"}


def test_the_true_sign_pattern_is_among_the_plausible_ones_and_starts_near_the_mirror(mirrored):
    c, x = mirrored
    assert len(sign_patterns(4)) == 15 and not (sign_patterns(4) == 1).all(axis=1).any()
    Phi, mass = x.spectrum.eigenvectors, x.spectrum.mass
    truth = np.sign(mass @ (Phi[:, 1:7] * Phi[c.perms[1], 1:7]))
    ids = np.arange(x.n)
    patterns, distances = plausible_patterns(x.spectrum, 6, ids, 4)
    assert np.array_equal(patterns[0], truth) and distances[0] < 1e-9 < distances[1]
    assert np.mean(pattern_map(x.spectrum, truth, ids) == c.perms[1]) > 0.5


def test_a_map_no_group_table_holds_is_dropped_and_a_partial_group_shrinks_to_a_subgroup():
    s = star(2)
    a = gisif.analyze(s.shape, k=40)
    probe = DiffusionProbe(a.spectrum)
    perms = np.array(s.perms)
    reverses = np.linalg.det(s.matrices) < 0
    assert np.array_equal(perms[0], np.arange(s.shape.n_vertices))
    wrong = np.random.default_rng(1).permutation(s.shape.n_vertices)  # a map that is no symmetry
    distances = composition_distances(probe, np.vstack([perms, wrong]))
    for trust in (0.2, 1.0):  # also when the wrong map looks more confident than the true ones (0.9)
        keep = consistent_elements(distances, np.append(reverses, False),
                                   np.append(np.r_[1.0, np.full(len(perms) - 1, 0.9)], trust))
        assert keep.tolist() == list(range(len(perms)))
    missing = np.delete(perms, 1, axis=0)  # one rotation lost: 19 maps are no group
    kept = consistent_elements(composition_distances(probe, missing), np.delete(reverses, 1), np.ones(len(missing)))
    subgroup = missing[kept]
    products = {tuple(A[B]) for A in subgroup for B in subgroup}
    # D5h's largest subgroups without a 5-fold rotation have order 4 (C2v)
    assert products == {tuple(T) for T in subgroup} and len(kept) == 4
    # C5's other powers are missing
    assert generated(composition_distances(probe, perms[:3]), np.array([0, 1]), 0.5) is None
