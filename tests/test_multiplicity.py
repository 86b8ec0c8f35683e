"""Automatic multiplicities (--eps auto), GISIF selection (--select auto) and `gisif groups`."""

from __future__ import annotations

import json

import numpy as np
import pytest

from gisif import Params
from gisif.analysis.pipeline import analyze, regroup
from gisif.app.cli import main
from gisif.errors import ParameterError
from gisif.experiments.evaluate import exact_groups, grouping_scores, transferred_groups
from gisif.experiments.perturb import gaussian_noise, mean_edge_length
from gisif.invariants.embedding import select_sfe_columns
from gisif.invariants.selection import STABLE, informative_columns, stable_columns
from gisif.analysis.params import parse_eps
from gisif.invariants.groups import group_eigenvalues
from gisif.invariants.multiplicity import auto_groups
from gisif.spectral.operators import laplace_beltrami
from gisif.spectral.spectrum import eigenpairs
from gisif.synthetic import rounded_box, sphere
from gisif.synthetic.variants import remeshed

from .conftest import SYNTHETIC, needs_perturb, shared_file


def spectrum_of(shape, k=60):
    return eigenpairs(*laplace_beltrami(shape), k)


def test_sphere_multiplicities_are_2l_plus_1():
    s = sphere(3).shape
    groups, evidence = auto_groups(spectrum_of(s, 50), s.V)
    assert (groups[:7, 1] - groups[:7, 0]).tolist() == [1, 3, 5, 7, 9, 11, 13]
    assert evidence[4]["basis"].startswith("gaps only")  # l = 4 splits into I_h classes 4 + 5 on the icosphere


def test_exact_star_groups_are_its_exact_degeneracies(exact_star):
    spec = spectrum_of(exact_star.shape)
    groups, evidence = auto_groups(spec, exact_star.shape.V)
    assert grouping_scores(groups, exact_groups(spec.eigenvalues), 50) == (True, 1.0)
    assert len(evidence) == len(groups)
    assert all(0.0 <= row["confidence"] <= 1.0 for row in evidence)


def test_a_known_symmetry_can_replace_the_self_map(exact_star):
    spec = spectrum_of(exact_star.shape)
    n = exact_star.shape.n_vertices
    rotation = next(p for p, name in zip(exact_star.perms, exact_star.names) if name.startswith("rotation 72 deg"))
    groups, evidence = auto_groups(spec, exact_star.shape.V, (np.arange(n), rotation))
    assert grouping_scores(groups, exact_groups(spec.eigenvalues), 50) == (True, 1.0)
    assert max(row["invariance"] for row in evidence[:20]) < 1e-6  # exact groups, tested by an exact symmetry


@needs_perturb
def test_perturbed_stars_against_their_transferred_truth(exact_star):
    reference = spectrum_of(exact_star.shape)
    other = remeshed(exact_star, 0.8 * mean_edge_length(exact_star.shape)).shape
    noisy = gaussian_noise(exact_star.shape, 0.05, seed=1)[0]
    rates = {}
    for name, shape in (("remeshed", other), ("noisy", noisy)):
        spec = spectrum_of(shape)
        truth = transferred_groups(reference, exact_star.shape.V, spec, shape.V)
        rates[name] = grouping_scores(auto_groups(spec, shape.V)[0], truth, 50)
        rates[name + " eps 0.1"] = grouping_scores(group_eigenvalues(spec.eigenvalues, 0.1, spec.area), truth, 50)
    assert rates["remeshed"][1] >= 0.9
    assert rates["noisy"] == (True, 1.0) and rates["noisy eps 0.1"][0] is False


def test_noisy_rounded_box_stays_simple():
    box = rounded_box(6).shape
    noisy = gaussian_noise(box, 0.05, seed=1)[0]
    groups, _ = auto_groups(spectrum_of(noisy), noisy.V)
    assert (groups[:50, 1] - groups[:50, 0] == 1).all()


def test_transferred_groups_of_an_unperturbed_shape_are_its_own(exact_star):
    spec = spectrum_of(exact_star.shape, 30)
    assert np.array_equal(transferred_groups(spec, exact_star.shape.V, spec, exact_star.shape.V),
                          exact_groups(spec.eigenvalues)[:len(exact_groups(spec.eigenvalues))])


def test_parse_eps():
    assert parse_eps("AUTO") == "auto" and parse_eps(0.2) == 0.2
    for bad in ("-1", "tiny", None):
        with pytest.raises(ParameterError):
            parse_eps(bad)


def test_analyze_auto_records_evidence_and_regroup_agrees(exact_star):
    a = analyze(exact_star.shape, k=40, eps="auto", select="auto")
    assert a.params.eps == "auto" and a.params.select == "auto"
    rows = a.group_table()
    assert {"gap_before", "invariance", "confidence", "basis", "sfe_error"} <= set(rows[1])
    again = regroup(analyze(exact_star.shape, k=40, eps=0.1, select="first"), eps="auto", select="auto")
    assert np.array_equal(again.groups, a.groups[:len(again.groups)])


def test_select_auto_keeps_every_invariant_gisif_of_an_exact_shape(star_analysis):
    fields, mass = star_analysis.gisifs, star_analysis.spectrum.mass
    columns, errors = stable_columns(fields, mass, star_analysis.shape.V, 15)
    assert np.array_equal(columns, informative_columns(fields, mass))
    assert set(select_sfe_columns(fields, mass, 15)) <= set(columns)
    assert np.nanmax(errors) < STABLE


def test_groups_command_prints_and_writes_the_table(tmp_path, capsys):
    out = tmp_path / "star.groups.json"
    assert main(["groups", str(SYNTHETIC / "star.off"), "--k", "30", "--out", str(out), "--no-cache"]) == 0
    text = capsys.readouterr().out
    assert "confidence" not in text and "conf" in text and "numerically equal" in text
    table = json.loads(out.read_text())
    assert table["eps"] == "auto" and [g["multiplicity"] for g in table["groups"]][:3] == [1, 2, 2]
    assert main(["groups", str(SYNTHETIC / "star.off"), "--k", "30", "--out", str(out)]) == 2  # no overwrite


def test_bad_eps_on_the_command_line_is_a_usage_error(capsys):
    with pytest.raises(SystemExit) as stop:
        main(["analyze", str(SYNTHETIC / "star.off"), "--eps", "often"])
    assert stop.value.code == 2 and "--eps 'often' must be a number" in capsys.readouterr().err


@pytest.mark.slow
def test_faust_auto_raises_the_raw_mirror_hit_rate():
    from gisif.experiments.evaluate import mirror_hit_rates
    from gisif.invariants.selfmap import sfd_self_map
    from gisif.shapes.geodesics import GeodesicDistances
    from gisif.shapes.io import read_shape, read_vts

    shape = read_shape(shared_file("meshes/faust_011.off"))
    a = read_vts(shared_file("symmetry/faust_011.vts"))[::10]
    b = read_vts(shared_file("symmetry/faust_011.sym.vts"))[::10]
    paper = analyze(shape, params=Params.paper())
    auto = regroup(paper, eps="auto", select="auto")
    radius = 0.1 * np.sqrt(paper.spectrum.area)
    rates = mirror_hit_rates({"paper": sfd_self_map(paper.sfe, shape.V, radius),
                              "auto": sfd_self_map(auto.sfe, shape.V, radius)},
                             a, b, GeodesicDistances(shape), paper.spectrum.area)
    assert rates["auto"] > rates["paper"] + 0.1


def test_large_mesh_uses_a_vertex_sample_and_keeps_exact_degeneracies(exact_star):
    import igl

    from gisif.invariants.selfmap import SAMPLE
    from gisif.shapes.shape import Shape

    V, F = igl.loop(exact_star.shape.V, exact_star.shape.F)  # a symmetric refinement, > SAMPLE vertices
    fine = Shape(V, F, "star_loop")
    assert fine.n_vertices > SAMPLE
    spec = spectrum_of(fine, 40)
    groups, _ = auto_groups(spec, fine.V)
    assert grouping_scores(groups, exact_groups(spec.eigenvalues), 35) == (True, 1.0)


def test_evidence_survives_writing_and_reading(tmp_path, exact_star):
    from gisif.analysis.saved import read_analysis, write_analysis

    a = analyze(exact_star.shape, k=30, eps="auto")
    paths = write_analysis(a, tmp_path)
    again = read_analysis(paths["npz"], exact_star.shape)
    assert again.params.eps == "auto" and again.evidence == json.loads(json.dumps(a.evidence))


def test_a_near_equal_pair_kept_apart_says_why():
    """Issue 38: ``gisif groups`` did not say why two eigenvalues closer than ``MAX_GAP`` were split; the evidence
    row now says it (the bundled torus: pairs 0.3-0.6 Weyl units apart whose GISIFs are each invariant alone)."""
    from gisif.analysis.pipeline import analyze
    from gisif.app.cli.analyze import format_groups
    from gisif.invariants.multiplicity import MAX_GAP
    from gisif.shapes.io import read_shape

    from .conftest import SYNTHETIC

    a = analyze(read_shape(SYNTHETIC / "torus.off"), k=30)
    near = [row for row in a.evidence[:-1] if row["gap_after"] <= MAX_GAP]
    assert near and all("invariant alone" in row["split_after"] for row in near)
    assert all(row["split_after"] is None for row in a.evidence if row["gap_after"] and row["gap_after"] > MAX_GAP)
    assert "kept apart" in format_groups(a).splitlines()[-1]
