import numpy as np
import pytest

from gisif.analysis.pipeline import analyze
from gisif.experiments.field_statistics import effective_rank, mean_abs_correlation, sparsity
from gisif.invariants.descriptors import hks
from gisif.shapes.io import read_shape

from .conftest import shared_file


def test_effective_rank_counts_independent_columns():
    rng = np.random.default_rng(1)
    base = rng.normal(size=(3000, 2))
    redundant = np.column_stack([base, base @ rng.normal(size=(2, 6))])
    assert effective_rank(redundant, np.ones(3000)) < 2.5
    assert effective_rank(rng.normal(size=(3000, 8)), np.ones(3000)) > 7.5


def test_sparsity_and_correlation_on_simple_fields():
    f = np.array([[1.0, 1.0], [0.0, 0.5], [0.0, 0.2], [0.0, 0.9]])
    assert sparsity(f).tolist() == [0.75, 0.0]
    assert mean_abs_correlation(np.column_stack([f[:, 0], -f[:, 0]]), np.ones(4)) == pytest.approx(1.0)


@pytest.mark.slow
def test_gisifs_carry_more_than_hks_on_a_shared_shape():
    a = analyze(read_shape(shared_file("meshes/tosca_cat0.off")))
    H, G = hks(a.spectrum), a.gisifs[:, 1:]
    assert effective_rank(G, a.spectrum.mass) > 10 * effective_rank(H, a.spectrum.mass)
    assert mean_abs_correlation(G, a.spectrum.mass) < mean_abs_correlation(H, a.spectrum.mass)
