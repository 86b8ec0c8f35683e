import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from gisif.errors import ParameterError
from gisif.invariants.groups import complete_groups, group_eigenvalues, multiplicities, weyl_spacing

spectra = arrays(np.float64, st.integers(1, 60), elements=st.floats(0, 1e3)).map(np.sort)


@given(spectra, st.floats(0, 5), st.floats(1e-3, 1e3))
def test_groups_partition_the_spectrum(values, eps, area):
    groups = group_eigenvalues(values, eps, area)
    assert groups[0, 0] == 0 and groups[-1, 1] == len(values)
    assert np.all(groups[1:, 0] == groups[:-1, 1])
    assert np.all(multiplicities(groups) >= 1)
    threshold = eps * weyl_spacing(area)
    for a, b in groups:
        assert np.all(np.diff(values[a:b]) < threshold)
    for (_, b), (c, _) in zip(groups[:-1], groups[1:]):
        assert values[c] - values[b - 1] >= threshold


@given(spectra, st.floats(0, 5), st.floats(1e-2, 1e2), st.floats(1e-3, 1e3))
def test_grouping_does_not_depend_on_scale(values, eps, area, scale):
    # scaling a surface by s multiplies its area by s^2 and divides its eigenvalues by s^2
    a = group_eigenvalues(values, eps, area)
    b = group_eigenvalues(values / scale**2, eps, area * scale**2)
    if not np.array_equal(a, b):  # only a gap at the threshold within rounding may flip
        gaps = np.diff(values) / weyl_spacing(area)
        assert np.min(abs(gaps - eps)) < 1e-9 * max(1.0, gaps.max())


def test_eps_zero_keeps_every_distinct_eigenvalue_apart():
    groups = group_eigenvalues(np.array([0.0, 1.0, 1.0, 2.0]), 0.0, 4 * np.pi)
    assert multiplicities(groups).tolist() == [1, 1, 1, 1]


def test_complete_groups_drops_a_group_cut_by_k():
    groups = group_eigenvalues(np.array([0.0, 2, 2, 2, 6, 6]), 0.1, 4 * np.pi)
    assert complete_groups(groups, 5).tolist() == [[0, 1], [1, 4]]
    assert complete_groups(groups, 6).tolist() == groups.tolist()


@pytest.mark.parametrize("bad", [np.array([]), np.array([2.0, 1.0])])
def test_bad_spectra(bad):
    with pytest.raises(ParameterError):
        group_eigenvalues(bad, 0.1, 1.0)


def test_negative_eps():
    with pytest.raises(ParameterError, match="eps"):
        group_eigenvalues(np.array([0.0, 1.0]), -1, 1.0)


def test_analyze_drops_a_repeated_eigenvalue_cut_by_k():
    from gisif.analysis.pipeline import analyze
    from gisif.synthetic import sphere

    a = analyze(sphere(3).shape, k=20, m=3)  # l = 4 occupies indices 16..24
    assert a.groups[-1, 1] == 16
    assert a.dropped_incomplete_group is True
    assert a.spectrum.k == 20
