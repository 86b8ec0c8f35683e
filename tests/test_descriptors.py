import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.stats import ortho_group

from gisif.invariants.descriptors import (adf, adf_from_gisifs, gisifs, hks, hks_from_gisifs, hks_times, wks,
                               wks_energies, wks_from_gisifs)
from gisif.invariants.groups import multiplicities


def relative_l2(f, g, mass):
    return np.sqrt(mass @ (f - g) ** 2) / np.sqrt(mass @ f**2)


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
def test_gisif_is_invariant_under_basis_rotation_in_each_group(sphere_analysis, seed):
    a = sphere_analysis
    Phi = a.spectrum.eigenvectors.copy()
    rng = np.random.default_rng(seed)
    for start, stop in a.groups:
        if stop - start > 1:
            Q = ortho_group.rvs(stop - start, random_state=rng)
            Phi[:, start:stop] = Phi[:, start:stop] @ Q
    rotated = gisifs(Phi, a.groups)
    assert abs(rotated - a.gisifs).max() <= 1e-10 * abs(a.gisifs).max()


def test_gisifs_integrate_to_multiplicity(sphere_analysis):
    # each φ_j has unit L²(S) norm, so ∫ f_g = |g|
    a = sphere_analysis
    np.testing.assert_allclose(a.spectrum.mass @ a.gisifs, multiplicities(a.groups), rtol=1e-10)


def test_star_gisifs_invariant_under_all_20_symmetries(exact_star, star_analysis):
    a = star_analysis
    assert set(multiplicities(a.groups)) <= {1, 2}  # D5h has irreps of dimension 1 and 2 only
    mass = a.spectrum.mass
    worst = max(relative_l2(a.gisifs[:, g], a.gisifs[perm, g], mass)
                for perm in exact_star.perms for g in range(len(a.groups)))
    assert worst < 1e-6


def test_star_default_grouping_gisifs_are_invariant(exact_star):
    from gisif.analysis.pipeline import analyze

    a = analyze(exact_star.shape)
    mass = a.spectrum.mass
    worst = max(relative_l2(a.gisifs[:, g], a.gisifs[perm, g], mass)
                for perm in exact_star.perms for g in range(len(a.groups)))
    assert worst < 1e-6


def test_single_eigenfunctions_are_not_invariant(exact_star, star_analysis):
    # the check above is not vacuous: one member of a 2-dim eigenspace is not symmetric
    a = star_analysis
    start = a.groups[multiplicities(a.groups) == 2][0, 0]
    phi2 = a.spectrum.eigenvectors[:, start] ** 2
    worst = max(relative_l2(phi2, phi2[perm], a.spectrum.mass) for perm in exact_star.perms)
    assert worst > 1e-2


@pytest.fixture(scope="module")
def grouped(star_analysis):
    a = star_analysis
    return a, a.spectrum.head(int(a.groups[-1, 1]))


def assert_same(direct, combined):
    assert abs(direct - combined).max() <= 1e-10 * abs(direct).max()


def test_hks_is_a_combination_of_gisifs(grouped):
    a, spec = grouped
    times = hks_times(spec.eigenvalues)
    assert len(times) == 100
    assert times[0] == pytest.approx(4 * np.log(10) / spec.eigenvalues[-1])
    assert times[-1] == pytest.approx(4 * np.log(10) / spec.eigenvalues[1])
    assert_same(hks(spec, times), hks_from_gisifs(a.gisifs, a.group_values, times))


def test_wks_is_a_combination_of_gisifs(grouped):
    a, spec = grouped
    energies, sigma = wks_energies(spec.eigenvalues)
    assert len(energies) == 100
    assert sigma == pytest.approx(6 * (energies[1] - energies[0]))
    assert_same(wks(spec, energies, sigma), wks_from_gisifs(a.gisifs, a.group_values, a.multiplicities,
                                                             energies, sigma))


def test_adf_is_a_combination_of_gisifs(grouped):
    a, spec = grouped
    assert_same(adf(spec, 0.3)[:, None], adf_from_gisifs(a.gisifs, a.group_values, 0.3)[:, None])


def test_hks_matches_its_definition(grouped):
    _, spec = grouped
    t = np.array([0.01, 0.1])
    expected = sum(np.exp(-spec.eigenvalues[j] * t)[None, :] * spec.eigenvectors[:, [j]] ** 2
                   for j in range(spec.k))
    np.testing.assert_allclose(hks(spec, t), expected, rtol=1e-12)


def test_wks_is_normalized_over_energies(grouped):
    _, spec = grouped
    # a function with φ_j² = 1/area for all j would give WKS = 1/area everywhere; check the
    # normalization directly: Σ_j w_j(e) = 1 for each energy
    from gisif.invariants.descriptors import wks_weights

    energies, sigma = wks_energies(spec.eigenvalues)
    W = wks_weights(spec.eigenvalues, np.ones(spec.k), energies, sigma)
    np.testing.assert_allclose(W.sum(axis=0), 1.0, rtol=1e-12)


def test_agd_and_mgd_are_symmetric_on_the_exact_star(exact_star, star_analysis):
    from gisif.experiments.baselines import agd, mgd
    from gisif.shapes.geodesics import GeodesicDistances
    from gisif.symmetry.minima import neighbourhood_graph

    shape, mass = exact_star.shape, star_analysis.spectrum.mass
    geodesics = GeodesicDistances(shape)
    average = agd(geodesics, mass, samples=None)
    # invariant up to the heat method's intrinsic Delaunay flips, which need not respect the symmetry
    for perm in exact_star.perms:
        assert np.abs(average[perm] - average).max() < 2e-3 * average.max()
    sampled = agd(geodesics, mass, samples=300, seed=2)
    assert np.corrcoef(sampled, average)[0, 1] > 0.98
    minimal = mgd(geodesics, average, neighbourhood_graph(shape))
    assert minimal.min() < 1e-3 * minimal.max() and np.all(minimal >= 0)
