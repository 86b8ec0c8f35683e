"""The library's front door: top-level names, arrays as input, parameters, the result's methods, errors."""

import numpy as np
import pytest

import gisif
from gisif.app.cli import main
from gisif.app.cli.messages import for_cli
from gisif.synthetic import creature, star


@pytest.fixture(scope="module")
def small_star():
    return star(1)


def test_every_exported_name_exists_and_errors_are_one_family():
    assert all(hasattr(gisif, name) for name in gisif.__all__)
    errors = [getattr(gisif, n) for n in gisif.__all__ if n.endswith("Error")]
    assert gisif.ResourceError in errors and all(issubclass(e, gisif.GisifError) for e in errors)


def test_analyze_takes_arrays(small_star):
    s = small_star.shape
    from_arrays = gisif.analyze(s.V, s.F, k=30)
    from_shape = gisif.analyze(s, k=30)
    np.testing.assert_allclose(from_arrays.spectrum.eigenvalues, from_shape.spectrum.eigenvalues)
    assert gisif.analyze(s.V, k=20).shape.is_point_cloud


def test_params_go_by_keyword_and_are_validated(small_star):
    with pytest.raises(gisif.ParameterError, match="params=... by keyword"):
        gisif.analyze(small_star.shape, gisif.Params())
    with pytest.raises(gisif.ParameterError, match="k = 0 must be an integer >= 1") as caught:
        gisif.analyze(small_star.shape, k=0)
    assert caught.value.arguments == ("k",)
    with pytest.raises(gisif.ParameterError, match="unknown analysis parameter"):
        gisif.Params().replace(kk=3)
    assert gisif.Params.from_json(gisif.Params.paper(k=7).to_json()) == gisif.Params.paper(k=7)


def test_defaults_give_the_exact_star_the_multiplicities_d5h_allows(small_star):
    assert set(gisif.analyze(small_star.shape, k=60).multiplicities.tolist()) == {1, 2}
    paper = gisif.analyze(small_star.shape, params=gisif.Params.paper(k=60))
    assert paper.params.eps == 0.1 and paper.params.select == "first"


def test_analysis_answers_the_common_questions(small_star):
    a = gisif.analyze(small_star.shape, k=30)
    assert len(repr(a).splitlines()) == 1 and "star" in repr(a)
    tip = int(np.argmax(small_star.shape.V[:, 0]))
    assert len(a.orbit(tip).ids) == 5  # the five arm tips
    labels = a.segment(4)
    assert all(np.array_equal(labels, labels[p]) for p in small_star.perms)
    assert a.hks().shape == (small_star.shape.n_vertices, 100)
    assert a.wks().shape == (small_star.shape.n_vertices, 100)
    np.testing.assert_allclose(a.sfd(tip)[small_star.perms[:, tip]], 0, atol=1e-6)


def test_mirror_checks_refine_k():
    a = gisif.analyze(creature(2).shape, k=40)
    with pytest.raises(gisif.ParameterError, match="refine_k = 4 must be at least 8"):
        a.mirror(refine_k=4)
    raw, refined = a.mirror(refine_k=60)
    assert np.mean(refined == creature(2).perms[1]) > 0.95


def test_regroup_keeps_the_spectrum(small_star):
    a = gisif.analyze(small_star.shape, k=30)
    b = gisif.regroup(a, eps=0.1, select="first")
    assert b.spectrum is a.spectrum and b.params == a.params.replace(eps=0.1, select="first")
    with pytest.raises(gisif.ParameterError, match="k cannot change"):
        gisif.regroup(a, k=40)


def test_the_command_line_names_its_options():
    from gisif.errors import Text, named

    error = gisif.ParameterError(f"{named('k')} = 5000 must be below 1980; pass a smaller {named('k')}")
    assert str(error) == "k = 5000 must be below 1980; pass a smaller k" and error.arguments == ("k",)
    assert for_cli(error) == "--k 5000 must be below 1980; pass a smaller --k"
    assert for_cli(Text(f"pass {named('force', True)} to overwrite")) == "pass --force to overwrite"
    assert for_cli(Text(f"{named('refine_k')} = 4 must be at least 6")) == "--refine-k 4 must be at least 6"
    assert for_cli("3 connected components: kept the largest") == "3 connected components: kept the largest"


def test_paper_preset_on_the_command_line(tmp_path, capsys):
    star_file = tmp_path / "star.off"
    gisif.write_mesh(star_file, star(1).shape)
    assert main(["groups", str(star_file), "--k", "30", "--paper", "--out", str(tmp_path / "g.json")]) == 0
    assert "eps = 0.1" in capsys.readouterr().out
    assert main(["groups", str(star_file), "--k", "30", "--paper", "--eps", "auto"]) == 0
    assert "eps = auto" in capsys.readouterr().out
    assert main(["mirror", str(star_file), "--k", "30", "--refine-k", "4", "--out", str(tmp_path / "m.npz")]) == 2
    assert "--refine-k 4 must be at least 8" in capsys.readouterr().err


def test_the_readme_library_tour_uses_top_level_names_only():
    """Only names of ``gisif`` itself (tests/test_readme.py runs the tour as written)."""
    import re
    from pathlib import Path

    readme = (Path(__file__).resolve().parents[1] / "README.md").read_text()
    tour = readme.split("## Library", 1)[1].split("```python", 1)[1].split("```", 1)[0]
    assert set(re.findall(r"\bgisif\.(\w+)", tour)) <= set(gisif.__all__)
