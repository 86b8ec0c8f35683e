"""Spectrum slicing, the measurement code of ``scripts/checks/slicing.py``: slices side by side give the same
certified spectrum as one run and as LAPACK."""

import sys
from pathlib import Path

import numpy as np
import pytest

from gisif.spectral.spectrum import eigenpairs

from .test_spectrum import problem_and_dense_eigenvalues

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scripts" / "checks"))
import slicing  # noqa: E402 - the script's module, beside check_slicing.py


def assert_same_as_lapack(spec, L, s, dense, k):
    assert spec.info["complete"] is True and spec.k == k
    np.testing.assert_allclose(spec.eigenvalues, dense[:k], rtol=0, atol=1e-8 * dense[k - 1])
    gram = spec.eigenvectors.T @ (s[:, None] * spec.eigenvectors)
    assert np.abs(gram - np.eye(k)).max() < 1e-10
    residual = L @ spec.eigenvectors - (s[:, None] * spec.eigenvectors) * spec.eigenvalues
    assert np.abs(residual).max() < 1e-8 * dense[k - 1] * np.abs(s[:, None] * spec.eigenvectors).max()


@pytest.mark.parametrize("name, k, workers", [("sphere3", 49, 2), ("sphere3", 60, 3), ("star", 100, 2),
                                              ("wheel", 90, 2)])
def test_sliced_spectrum_equals_lapack(name, k, workers):
    """Repeated eigenvalues (the sphere's 2l + 1, the star's and wheel's pairs) at and across the slice boundaries."""
    L, s, dense = problem_and_dense_eigenvalues(name)
    spec = slicing.sliced_spectrum(L, s, k, workers, workers, method="lanczos")
    assert spec.info["solver"] == "lanczos-shift-invert-sliced" and len(spec.info["slices"]) == workers
    assert_same_as_lapack(spec, L, s, dense, k)


def test_in_process_slices_equal_forked_ones(monkeypatch):
    L, s, dense = problem_and_dense_eigenvalues("sphere4")
    forked = slicing.sliced_spectrum(L, s, 40, 2, 2)
    monkeypatch.setattr(slicing.multiprocessing, "get_all_start_methods", lambda: ["spawn"])
    inline = slicing.sliced_spectrum(L, s, 40, 2, 2)
    np.testing.assert_allclose(inline.eigenvalues, forked.eigenvalues, rtol=0, atol=1e-10 * dense[39])


@pytest.mark.parametrize("factor", [0.3, 3.0])
def test_a_slice_centred_badly_still_gives_the_complete_spectrum(monkeypatch, factor):
    """Weyl's estimate far off (a gap between the slices, or a slice beyond k): the count and fill complete it."""
    L, s, dense = problem_and_dense_eigenvalues("sphere3")
    weyl = slicing.weyl_eigenvalue
    monkeypatch.setattr(slicing, "weyl_eigenvalue", lambda j, area: factor * weyl(j, area))
    monkeypatch.setattr(slicing, "SLICE_MARGIN", 0)
    spec = slicing.sliced_spectrum(L, s, 49, 2, 2)
    assert_same_as_lapack(spec, L, s, dense, 49)


def test_merged_slices_take_each_eigenvalue_once():
    rng = np.random.default_rng(0)
    basis = np.linalg.qr(rng.standard_normal((30, 12)))[0]
    values = np.array([0, 1, 2, 2, 2, 3, 4, 5, 5, 6, 7, 8], float)
    lower = (values[:9], basis[:, :9], {})
    upper = (values[4:], basis[:, 4:], {})  # one member of the triple 2 at its lower end
    merged_values, merged_vectors = slicing.merged_slices([lower, upper], 8.0)
    np.testing.assert_array_equal(merged_values, values)
    assert np.allclose(merged_vectors.T @ merged_vectors, np.eye(12))


def test_the_library_runs_one_solve():
    L, s, _ = problem_and_dense_eigenvalues("star")
    assert "slices" not in eigenpairs(L, s, 40, workers=2).info


def test_slices_in_this_process_with_one_worker():
    """With one worker the slices run one after the other here."""
    L, s, dense = problem_and_dense_eigenvalues("sphere3")
    spec = slicing.sliced_spectrum(L, s, 49, 2, 1)
    assert len(spec.info["slices"]) == 2
    assert_same_as_lapack(spec, L, s, dense, 49)
