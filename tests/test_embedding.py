import numpy as np
import pytest

from gisif.errors import ParameterError
from gisif.invariants.embedding import l2_norms, nonconstant_columns, select_sfe_columns, sfd, sfd_between, sfe


def test_sfe_columns_have_unit_l2_norm(star_analysis):
    a = star_analysis
    np.testing.assert_allclose(l2_norms(a.sfe, a.spectrum.mass), 1.0, rtol=1e-12)
    assert a.sfe.shape == (a.shape.n_vertices, 15)


def test_constant_gisif_is_skipped(star_analysis):
    a = star_analysis
    assert 0 not in a.sfe_columns  # λ₀'s GISIF is the constant 1/area
    assert a.sfe_columns.tolist() == list(range(1, 16))
    assert nonconstant_columns(np.ones((5, 1)), np.ones(5)).size == 0


def test_sfd_is_symmetric_and_zero_on_the_diagonal(star_analysis):
    E = star_analysis.sfe
    ids = np.array([0, 10, 200, 700])
    D = sfd_between(E, ids, ids)
    np.testing.assert_allclose(D, D.T, atol=1e-12)
    # sfd_between takes the square root of |a|² + |b|² − 2a·b, so a zero distance comes out as the root of
    # the rounding error of that sum: up to sqrt(m·ε)·|a| (measured 0 to 4e-8 here, depending on the CPU's
    # BLAS kernel; 1e-6 bound), against distances of 1.5 and more between these distinct vertices
    zero = 4 * np.sqrt(E.shape[1] * np.finfo(float).eps) * np.linalg.norm(E[ids], axis=1).max()
    assert zero < 1e-5 < 1e-2 * D[~np.eye(len(ids), dtype=bool)].min()
    np.testing.assert_allclose(np.diag(D), 0, atol=zero)
    for row, i in enumerate(ids):
        np.testing.assert_allclose(D[row], sfd(E, i)[ids], atol=zero)


def test_sfd_vanishes_on_the_symmetry_orbit(exact_star, star_analysis):
    E = star_analysis.sfe
    source = 123
    orbit = exact_star.perms[:, source]
    assert sfd(E, source)[orbit].max() < 1e-8 * np.abs(E).max()


def test_fewer_groups_than_m_uses_all(sphere_analysis):
    a = sphere_analysis
    assert len(a.sfe_columns) == len(a.groups) - 1 < 15
    assert a.record()["m_used"] == len(a.sfe_columns)


def test_m_must_be_positive(star_analysis):
    with pytest.raises(ParameterError, match="m = 0 must be at least 1"):
        select_sfe_columns(star_analysis.gisifs, star_analysis.spectrum.mass, 0)


def test_sfe_of_given_columns():
    f = np.array([[1.0, 2.0], [1.0, 4.0]])
    out = sfe(f, np.array([1.0, 1.0]), np.array([1]))
    np.testing.assert_allclose(out[:, 0], np.array([2.0, 4.0]) / np.sqrt(20))


@pytest.mark.parametrize("search", ["tree", "mixed", "exhaustive"])
def test_self_map_is_the_nearest_sfd_match_outside_the_neighbourhood(search):
    """The k-d tree search, the tree with some vertices searched exhaustively, and the blocked exhaustive one."""
    from gisif.invariants.selfmap import _all_candidates_near, _SquaredDistances, sfd_self_map

    rng = np.random.default_rng(7)
    V = rng.random((1500, 3))
    dense = search == "exhaustive"
    # an embedding that follows the positions (every SFE neighbour is near: exhaustive) or is mirror-invariant
    E = (V if dense else np.abs(V[:, :2] - 0.5)) + 0.01 * rng.standard_normal((len(V), 3 if dense else 2))
    if search == "mixed":  # 100 vertices close together in space and in the embedding: all their candidates near
        V[:100] = 0.9 + 0.01 * rng.random((100, 3))
        E[:100] = 2.0 + 0.001 * rng.random((100, 2))
    radius = 0.3 if dense else 0.05
    probe = np.arange(0, len(V), 25)
    assert (_all_candidates_near(_SquaredDistances(E), V, probe, 32, radius).mean() > 0.5) == dense  # the path taken
    if not dense:  # the vertices whose candidates are all near, searched exhaustively after the tree
        near = _all_candidates_near(_SquaredDistances(E), V, np.arange(len(V)), 32, radius)
        assert near.sum() == (100 if search == "mixed" else 0)
    distance = ((E[:, None, :] - E[None, :, :]) ** 2).sum(axis=2)
    distance[np.linalg.norm(V[:, None, :] - V[None, :, :], axis=2) <= radius] = np.inf
    assert np.array_equal(sfd_self_map(E, V, radius), distance.argmin(axis=1))


def test_support_fraction_is_the_area_above_the_level():
    from gisif.invariants.embedding import support_fractions

    fields = np.array([[1.0, -2.0], [0.5, 0.01], [0.01, 0.5]])
    mass = np.array([1.0, 2.0, 3.0])
    assert np.allclose(support_fractions(fields, mass, level=0.1), [3 / 6, 4 / 6])
