"""gisif.symmetry.maps: functional maps and their projections, point maps, ZoomOut, the measures of a map
and the sign-pattern starts."""

import numpy as np
import pytest

from gisif.symmetry.maps.fmaps import (
    block_orthogonal,
    functional_map,
    group_blocks,
    nearest_involution,
    nearest_orthogonal,
    symmetry_functional_map,
)
from gisif.symmetry.maps.measures import (
    DiffusionProbe,
    GeodesicDistortion,
    confidence,
    coverage,
    eigenspace_residual,
    fixed_fraction,
    fixed_vertices,
    map_orientation,
)
from gisif.symmetry.maps.pointmaps import EXHAUSTIVE_POINTS, KD_TREE_DIMENSIONS, nearest, nearest_rows, point_map
from gisif.symmetry.maps.signs import pattern_map, plausible_patterns, sign_patterns
from gisif.symmetry.maps.zoomout import full_map, growing_schedule, zoomout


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

    from gisif.symmetry.maps import fmaps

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
    _, C = zoomout(x.spectrum, start, sizes, nearest_involution, ids)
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


def test_the_true_sign_pattern_is_among_the_plausible_ones_and_starts_near_the_mirror(mirrored):
    c, x = mirrored
    assert len(sign_patterns(4)) == 15 and not (sign_patterns(4) == 1).all(axis=1).any()
    Phi, mass = x.spectrum.eigenvectors, x.spectrum.mass
    truth = np.sign(mass @ (Phi[:, 1:7] * Phi[c.perms[1], 1:7]))
    ids = np.arange(x.n)
    patterns, distances = plausible_patterns(x.spectrum, 6, ids, 4)
    assert np.array_equal(patterns[0], truth) and distances[0] < 1e-9 < distances[1]
    assert np.mean(pattern_map(x.spectrum, truth, ids) == c.perms[1]) > 0.5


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
