from functools import lru_cache

import numpy as np
import pytest
import scipy.linalg

from gisif.analysis.pipeline import analyze
from gisif.errors import ParameterError, SolverError
from gisif.spectral.operators import laplace_beltrami
from gisif.spectral.spectrum import backward_errors, eigenpairs, eigenvalue_count
from gisif.synthetic import BUNDLED, sphere


def degree(j):
    return np.floor(np.sqrt(j)).astype(int)


def test_unit_sphere_eigenvalues_are_l_l_plus_1(sphere_analysis):
    ev = sphere_analysis.spectrum.eigenvalues
    j = np.arange(1, 25)  # l = 1..4
    l = degree(j)
    assert abs(ev[0]) < 1e-10
    np.testing.assert_allclose(ev[j], l * (l + 1), rtol=0.01)


def test_unit_sphere_default_grouping_gives_2l_plus_1(sphere_analysis):
    assert sphere_analysis.multiplicities[:5].tolist() == [1, 3, 5, 7, 9]


def test_eigenvectors_are_mass_orthonormal_and_sorted(sphere_analysis):
    spec = sphere_analysis.spectrum
    gram = spec.eigenvectors.T @ (spec.mass[:, None] * spec.eigenvectors)
    assert abs(gram - np.eye(spec.k)).max() < 1e-10
    assert np.all(np.diff(spec.eigenvalues) >= 0)
    assert spec.info["max_backward_error"] < 1e-12


def test_residuals_are_small(sphere_analysis):
    spec = sphere_analysis.spectrum
    L, s = laplace_beltrami(sphere_analysis.shape)
    Phi, lam = spec.eigenvectors[:, 1:], spec.eigenvalues[1:]
    residual = np.linalg.norm(L @ Phi - (s[:, None] * Phi) * lam, axis=0) / np.linalg.norm(L @ Phi, axis=0)
    assert residual.max() < 1e-8


def test_finer_mesh_converges_quadratically():
    errors = []
    for level in (2, 3):
        ev = eigenpairs(*laplace_beltrami(sphere(level).shape), k=4).eigenvalues
        errors.append(abs(ev[1:4] / 2 - 1).max())
    assert errors[1] < errors[0] / 3  # O(h^2): halving h divides the error by ~4


@pytest.mark.parametrize("k", [0, 162, 500])
def test_k_out_of_range(k):
    with pytest.raises(ParameterError, match="k ="):
        eigenpairs(*laplace_beltrami(sphere(2).shape), k=k)


def test_zero_mass_is_refused():
    L, s = laplace_beltrami(sphere(1).shape)
    s = s.copy()
    s[3] = 0.0
    with pytest.raises(ParameterError, match="zero or negative mass"):
        eigenpairs(L, s, k=3)


def test_head_keeps_the_first_pairs(sphere_analysis):
    head = sphere_analysis.spectrum.head(10)
    assert head.k == 10 and head.eigenvectors.shape[1] == 10
    assert head.info["k"] == 10
    assert head.info["count"] == 9  # λ₀ and l = 1, 2 lie below the top eigenvalue (l = 3, cut by the head)


# --- completeness: every member of every repeated eigenvalue, checked against dense LAPACK -------------

CERTIFIED_SHAPES = {
    "sphere2": lambda: sphere(2), "sphere3": lambda: sphere(3), "sphere4": lambda: sphere(4),
    **{name: BUNDLED[f"{name}.off"] for name in ("star", "wheel", "octopus", "cup", "torus", "rounded_box")},
}


@lru_cache(maxsize=None)
def problem_and_dense_eigenvalues(name):
    """(L, s) of a shape and its 121 smallest eigenvalues from dense LAPACK."""
    L, s = laplace_beltrami(CERTIFIED_SHAPES[name]().shape)
    dense = scipy.linalg.eigh(L.toarray(), np.diag(s), eigvals_only=True, subset_by_index=[0, 120])
    return L, s, dense


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(CERTIFIED_SHAPES))
def test_no_k_from_2_to_120_loses_an_eigenvalue(name):
    L, s, dense = problem_and_dense_eigenvalues(name)
    for k in range(2, 121):
        spec = eigenpairs(L, s, k, method="lanczos")  # the block solver, which "auto" picks on large meshes
        assert spec.info["complete"] is True
        np.testing.assert_allclose(spec.eigenvalues, dense[:k], rtol=0, atol=1e-8 * dense[k - 1],
                                   err_msg=f"{name}, k = {k}")


@pytest.mark.parametrize("name", ["sphere3", "star", "torus"])
def test_eigenvalue_count_equals_the_dense_count(name):
    L, s, dense = problem_and_dense_eigenvalues(name)
    gaps = np.flatnonzero(np.diff(dense) > 1e-3 * dense[-1])  # well inside a gap, never on an eigenvalue
    for j in gaps[::7]:
        sigma = (dense[j] + dense[j + 1]) / 2
        assert eigenvalue_count(L, s, sigma) == j + 1


def test_certificate_is_recorded(sphere_analysis):
    info = sphere_analysis.spectrum.info
    assert info["complete"] is True and info["certificate"] == "inertia"
    assert info["count"] == np.count_nonzero(sphere_analysis.spectrum.eigenvalues < info["count_shift"])


def test_a_dropped_eigenvector_is_fetched_again(monkeypatch):
    """ARPACK losing one member of a repeated eigenvalue (injected): the count notices, the pair is fetched."""
    import gisif.spectral.spectrum as spectrum

    L, s, dense = problem_and_dense_eigenvalues("sphere4")
    solve_all = spectrum.shift_invert_eigenpairs

    def drop_one(solve, L, mass, k, sigma, method):
        values, vectors, used = solve_all(solve, L, mass, k + 1, sigma, method)
        keep = np.delete(np.arange(k + 1), 6)  # one of the five l = 2 pairs
        return values[keep], vectors[:, keep], used

    monkeypatch.setattr(spectrum, "shift_invert_eigenpairs", drop_one)
    spec = eigenpairs(L, s, 20)
    assert spec.info["complete"] is True and spec.info["filled"] >= 1
    np.testing.assert_allclose(spec.eigenvalues, dense[:20], rtol=0, atol=1e-8 * dense[19])
    gram = spec.eigenvectors.T @ (s[:, None] * spec.eigenvectors)
    assert np.abs(gram - np.eye(20)).max() < 1e-10
    assert_recorded_error_is_the_pairs(spec, L, s)


def test_the_recorded_backward_error_is_recomputed_when_pairs_were_fetched(monkeypatch):
    """When the count fetches pairs they are sorted in among the checked ones, so the check's errors no longer
    line up with the pairs: the recorded error is then computed afresh (a large one, injected, must not be kept)."""
    import gisif.spectral.spectrum as spectrum

    L, s, _ = problem_and_dense_eigenvalues("sphere4")
    solve_all, check = spectrum.shift_invert_eigenpairs, spectrum._checked_pairs

    def drop_one(solve, L, mass, k, sigma, method):
        values, vectors, used = solve_all(solve, L, mass, k + 1, sigma, method)
        keep = np.delete(np.arange(k + 1), 6)
        return values[keep], vectors[:, keep], used

    def checked_with_a_marked_last_error(L, mass, values, vectors):
        values, vectors, errors = check(L, mass, values, vectors)
        return values, vectors, np.where(np.arange(len(errors)) == len(errors) - 1, 1.0, errors)

    monkeypatch.setattr(spectrum, "shift_invert_eigenpairs", drop_one)
    monkeypatch.setattr(spectrum, "_checked_pairs", checked_with_a_marked_last_error)
    spec = eigenpairs(L, s, 20)
    assert spec.info["filled"] >= 1 and spec.info["max_backward_error"] < 1e-12


def assert_recorded_error_is_the_pairs(spec, L, s):
    """The recorded largest backward error is that of the pairs returned (reused from the check, not recomputed):
    the same up to rounding (a backward error is relative already; at machine precision it is rounding noise)."""
    recomputed = backward_errors(L, s, spec.eigenvalues, spec.eigenvectors).max()
    assert abs(spec.info["max_backward_error"] - recomputed) < 100 * np.finfo(float).eps


def test_the_recorded_backward_error_is_the_returned_pairs():
    L, s = laplace_beltrami(sphere(3).shape)
    spec = eigenpairs(L, s, 30)
    assert spec.info["filled"] == 0
    assert_recorded_error_is_the_pairs(spec, L, s)


def test_a_spectrum_that_cannot_be_completed_is_an_error(monkeypatch):
    import gisif.spectral.spectrum as spectrum

    L, s, _ = problem_and_dense_eigenvalues("sphere4")
    solve_all = spectrum.shift_invert_eigenpairs

    def drop_one(solve, L, mass, k, sigma, method):
        values, vectors, used = solve_all(solve, L, mass, k + 1, sigma, method)
        keep = np.delete(np.arange(k + 1), 6)
        return values[keep], vectors[:, keep], used

    monkeypatch.setattr(spectrum, "shift_invert_eigenpairs", drop_one)
    monkeypatch.setattr(spectrum, "deflated_eigenpairs", lambda *args: (np.empty(0), np.empty((len(s), 0))))
    with pytest.raises(SolverError, match="cannot be certified complete"):
        eigenpairs(L, s, 20)


def test_a_count_below_the_pairs_found_is_an_error(monkeypatch):
    import gisif.spectral.spectrum as spectrum

    L, s, _ = problem_and_dense_eigenvalues("sphere4")
    monkeypatch.setattr(spectrum, "eigenvalue_count", lambda L, mass, sigma: 3)
    with pytest.raises(SolverError, match="fewer than"):
        eigenpairs(L, s, 20)


@pytest.mark.parametrize("level, degrees", [(2, 5), (3, 6), (4, 6)])
def test_unit_sphere_multiplicities_at_every_k_that_cuts_no_group(level, degrees):
    """1, 3, 5, 7, 9, 11 from analyze, at k = (l + 1)² (no group cut); on the 162-vertex sphere(2)
    l = 5 splits by 0.8 Weyl spacings (discretization), so there only up to l = 4.

    ε = 0.8 Weyl spacings is over twice every gap inside a cluster (at most 0.23, sphere(3), l = 5)
    and under half of every gap between clusters (at least 1.9, l = 0 to 1), so the decision is far
    from its threshold on any machine (the machines differ by ~1e-13)."""
    eps = 0.8
    _, s, dense = problem_and_dense_eigenvalues(f"sphere{level}")
    weyl = 4 * np.pi / s.sum()
    degree = np.floor(np.sqrt(np.arange(36))).astype(int)
    for l in range(degrees):  # spread inside each cluster and gap to the next, in Weyl units
        cluster = dense[:36][degree == l]
        assert np.diff(cluster).max(initial=0) / weyl < eps / 2
        assert (dense[(l + 1) ** 2] - cluster.max()) / weyl > 2 * eps
    for top in range(1, degrees):
        k = (top + 1) ** 2
        a = analyze(sphere(level).shape, k=k, eps=eps, m=min(4, top), select="first")
        assert a.multiplicities.tolist() == [2 * l + 1 for l in range(top + 1)], f"level {level}, k = {k}"


# --- the block Lanczos solver against ARPACK and LAPACK ------------------------------------------------

@pytest.mark.parametrize("name, k", [("sphere4", 49), ("star", 60), ("wheel", 80)])
def test_block_lanczos_equals_arpack_and_lapack(name, k):
    L, s, dense = problem_and_dense_eigenvalues(name)
    ours, theirs = eigenpairs(L, s, k, method="lanczos"), eigenpairs(L, s, k, method="arpack")
    assert ours.info["solver"] == "lanczos-shift-invert" and theirs.info["solver"] == "arpack-shift-invert"
    for spec in (ours, theirs):
        assert spec.info["complete"] is True
        np.testing.assert_allclose(spec.eigenvalues, dense[:k], rtol=0, atol=1e-10 * dense[k - 1])
        gram = spec.eigenvectors.T @ (s[:, None] * spec.eigenvectors)
        assert np.abs(gram - np.eye(k)).max() < 1e-10
    np.testing.assert_allclose(ours.eigenvalues, theirs.eigenvalues, rtol=0, atol=1e-10 * dense[k - 1])


@pytest.mark.parametrize("level", [3, 4])
def test_block_lanczos_keeps_every_multiplicity_of_the_unit_sphere(level):
    """A count, not residuals: 2l + 1 eigenvalues in the cluster of every degree l ≤ 9 at k = 100."""
    L, s, dense = problem_and_dense_eigenvalues(f"sphere{level}")
    values = eigenpairs(L, s, 100, method="lanczos").eigenvalues
    degree = np.floor(np.sqrt(np.arange(100))).astype(int)
    for l in range(10):  # each cluster lies within ±0.25 Weyl spacings of its dense mean, far from the next
        centre = dense[:100][degree == l].mean()
        window = 0.25 * abs(centre - dense[l * l - 1 if l else 1])
        assert np.count_nonzero(np.abs(values - centre) < window) == 2 * l + 1


def test_the_basis_stays_semi_orthogonal_with_partial_reorthogonalization():
    """The Ritz vectors of the semi-orthogonal basis are orthonormal to about √ε (Simon), from fewer full
    reorthogonalizations than steps."""
    from gisif.spectral.lanczos import block_lanczos
    from gisif.spectral.solvers import lanczos_shift, shifted_solver

    L, s, _ = problem_and_dense_eigenvalues("sphere4")
    sigma, root = lanczos_shift(s), np.sqrt(s)[:, None]
    solve = shifted_solver(L, s, sigma)
    theta, Y, info = block_lanczos(lambda Z: root * solve(root * Z), len(s), 100)
    assert np.abs(Y.T @ Y - np.eye(100)).max() < 1e-6
    assert 0 < info["reorthogonalizations"] < info["steps"]


def test_block_lanczos_falls_back_to_arpack_beyond_its_basis_cap(monkeypatch):
    import gisif.spectral.solvers as solvers

    L, s, dense = problem_and_dense_eigenvalues("star")
    monkeypatch.setattr(solvers, "lanczos_basis_cap", lambda n, k: k + 8)  # too small to converge
    spec = eigenpairs(L, s, 30, method="lanczos")
    assert spec.info["solver"] == "arpack-shift-invert"
    np.testing.assert_allclose(spec.eigenvalues, dense[:30], rtol=0, atol=1e-10 * dense[29])


def test_an_unknown_method_is_refused():
    with pytest.raises(ParameterError, match="method"):
        eigenpairs(*laplace_beltrami(sphere(3).shape), k=10, method="lobpcg")


def test_an_exhausted_krylov_space_goes_on_from_fresh_directions():
    """Ten distinct eigenvalues, 30 copies each: the block Krylov space of a 4-vector start is 40-dimensional;
    its deflated blocks are replaced by random directions, and every Ritz pair returned is an exact one."""
    from gisif.spectral.lanczos import block_lanczos

    A = np.diag(np.repeat(1 / np.arange(1.0, 11.0), 30))
    theta, Y, _ = block_lanczos(lambda Z: A @ Z, 300, 40)
    assert np.abs(Y.T @ Y - np.eye(40)).max() < 1e-10
    assert np.abs(A @ Y - Y * theta).max() < 1e-10
    assert set(np.round(1 / theta, 8)) <= {1.0, 2.0, 3.0}


@pytest.mark.parametrize("condition", [1.0, 1e4, 1e7])
def test_a_block_is_orthonormalized_to_working_precision_however_it_is_conditioned(condition):
    """CholQR2 (W C⁻¹ by the block's own inverse) up to the Householder fallback's condition, checked against the
    factorization's definition: Q R = W and Qᵀ Q = I to a few ε, whatever the columns' scale."""
    from gisif.spectral.lanczos import orthonormal_block

    rng = np.random.default_rng(3)
    U, _ = np.linalg.qr(rng.standard_normal((20_000, 4)))
    W = U @ np.diag([1.0, 3.0, 1e3, 1e3 * condition]) @ np.linalg.qr(rng.standard_normal((4, 4)))[0]
    Q, R = orthonormal_block(W, rng)
    eps = np.finfo(float).eps
    assert np.abs(Q.T @ Q - np.eye(4)).max() < 100 * eps
    assert np.linalg.norm(Q @ R - W, axis=0).max() < 100 * eps * np.linalg.norm(W, 2)
    assert np.allclose(np.tril(R, -1), 0.0)
