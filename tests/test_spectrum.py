import numpy as np
import pytest

from gisif.errors import ParameterError
from gisif.spectral.operators import laplace_beltrami
from gisif.spectral.spectrum import eigenpairs
from gisif.synthetic import sphere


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
