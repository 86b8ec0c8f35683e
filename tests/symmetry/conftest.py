"""Fixtures of the symmetry tools' tests."""

import pytest

import gisif
from gisif.synthetic import creature


@pytest.fixture(scope="session")
def mirrored():
    """The exactly bilateral creature (level 2) and its symmetry input with 60 eigenpairs."""
    c = creature(2)
    return c, gisif.analyze(c.shape, k=40, solve_k=60).symmetry_input(60)
