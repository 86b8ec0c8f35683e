"""gisif.symmetry.inputs and params: the input value, its checks, the parameters and the context."""

import numpy as np
import pytest

import gisif
from gisif.errors import ArgumentTypeError, ParameterError
from gisif.symmetry.inputs import SymmetryContext, SymmetryInput, checked_input
from gisif.symmetry.params import SymmetryParams
from gisif.synthetic import creature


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
    assert checked_input(x) is x
    with pytest.raises(ArgumentTypeError, match="SymmetryInput"):
        checked_input("shape.off")
    with pytest.raises(ArgumentTypeError, match="symmetry_input"):
        gisif.mirror_maps(gisif.analyze(c.shape, k=20))  # an analysis makes its input: no duck typing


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
