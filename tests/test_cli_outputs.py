"""gisif.app.cli.outputs: every output of a run is claimed before the work, and two of them never name one file
(issue 35, item 1: ``--json-out`` naming a result replaced it with the JSON summary)."""

import numpy as np
import pytest

from gisif.shapes.io import write_mesh
from gisif.synthetic import sphere, write_symmetric_shape

from .conftest import needs_perturb, needs_viewer
from .runs import K, cli, one_error_line

#: Each command with an output that ``--json-out`` names too (``O``: the output folder, ``S``: the shape).
COLLISIONS = [
    (["analyze", "S", "--out", "O", "--force"], "O/s.npz"),
    (["analyze", "S", "--out", "O", "--format", "vtu"], "O/s.vtu"),
    (["analyze", "S", "--out", "O"], "O/./s.json"),
    (["mirror", "S", "--out", "O/m.npz"], "O/m.npz"),
    (["symmetries", "S", "--out", "O/m.npz"], "O/m.npz"),
    (["segment", "S", "--clusters", 2, "--out", "O"], "O/s.segments.ply"),
    (["orbits", "S", "--source", 0, "--out", "O/o.json"], "O/o.json"),
    (["groups", "S", "--out", "O/g.json"], "O/g.json"),
    (["evaluate", "S", "--symmetry", "S.symmetry.npz", "--out", "O/e.json"], "O/e.json"),
    pytest.param(["repair", "S", "--out", "O/r.off"], "O/r.off.repair.json", marks=needs_perturb),
    (["perturb", "S", "--noise", 0.01, "--out", "O/p.off"], "O/p.off"),
    (["synth", "star", "--out", "O/y.off"], "O/y.off.symmetry.npz"),
    (["batch", "S", "--out", "O"], "O/summary.csv"),
    (["batch", "S", "--out", "O"], "O/s.manifest.json"),
]


@pytest.mark.parametrize(("command", "json_out"), COLLISIONS, ids=lambda v: v if isinstance(v, str) else v[0])
def test_json_out_naming_an_output_of_the_run_is_refused_before_any_work(tmp_path, command, json_out):
    write_symmetric_shape(tmp_path / "s.off", sphere(1))
    (tmp_path / "o").mkdir()

    def place(word):
        text = str(word)
        return text.replace("O", str(tmp_path / "o"), 1) if text.startswith("O") else (
            text.replace("S", str(tmp_path / "s.off"), 1) if text.startswith("S") else text)

    args = [place(word) for word in command]
    needs_k = command[0] not in ("repair", "perturb", "synth")
    result = cli(*args, *(["--k", K] if needs_k else []), "--json-out", place(json_out), cache=tmp_path / "c")
    line = one_error_line(result)
    assert "named twice" in line and "--json-out" in line
    assert sorted(p.name for p in (tmp_path / "o").iterdir()) == []  # nothing written, no claim left
    assert not (tmp_path / "c").exists()  # no spectrum was computed


def test_json_out_beside_the_outputs_is_written(tmp_path):
    write_mesh(tmp_path / "s.off", sphere(1).shape)
    result = cli("analyze", tmp_path / "s.off", "--k", K, "--out", tmp_path / "o", "--json-out",
                 tmp_path / "o" / "run.json")
    assert result.returncode == 0, result.stderr
    assert sorted(p.name for p in (tmp_path / "o").iterdir()) == ["run.json", "s.json", "s.npz", "s.ply"]


# -- the small holes of issue 35, item 10 ---------------------------------------------------------------------------

def test_out_dash_is_refused_not_written_as_a_file_named_dash(tmp_path):
    write_mesh(tmp_path / "s.off", sphere(1).shape)
    line = one_error_line(cli("analyze", tmp_path / "s.off", "--k", K, "--out", "-", cwd=tmp_path))
    assert "'-' names no file" in line and "--json" in line
    assert not (tmp_path / "-").exists()


def test_a_mesh_output_of_an_unwritable_format_is_refused_by_its_own_name(tmp_path):
    line = one_error_line(cli("synth", "star", "--out", tmp_path / "s.xyz"))
    assert f"{tmp_path / 's.xyz'}: can write .off, .obj or .ply" in line and ".stage" not in line
    assert list(tmp_path.iterdir()) == []


def test_k_beyond_the_shape_is_refused_without_an_estimate_first(tmp_path):
    write_mesh(tmp_path / "s.off", sphere(1).shape)
    result = cli("analyze", tmp_path / "s.off", "--k", 1000000, "--out", tmp_path / "o")
    assert "--k <=" in one_error_line(result) and "note:" not in result.stderr


def test_a_library_advice_is_said_as_the_option_that_follows_it_on_one_line(tmp_path):
    from gisif.shapes.shape import Shape

    ball = sphere(1).shape
    # two findings: a duplicate face and a degenerate one
    write_mesh(tmp_path / "d.off", Shape(ball.V, np.vstack([ball.F, ball.F[:1], [[0, 0, 1]]])))
    line = one_error_line(cli("analyze", tmp_path / "d.off", "--k", K, "--out", tmp_path / "o"))
    assert line.endswith("pass --repair to fix it") and line.count("--repair") == 1 and "repair=True" not in line
    assert "repeat another face" in line and "degenerate" in line


def test_batch_says_what_it_left_out(tmp_path):
    folder = tmp_path / "in"
    folder.mkdir()
    write_mesh(folder / "cat.off", sphere(1).shape)
    write_mesh(folder / ".draft.off", sphere(1).shape)
    result = cli("batch", folder, "--k", K, "--out", tmp_path / "out", "--jobs", 1)
    assert result.returncode == 0 and "left out 1 hidden shape file" in result.stderr
    line = one_error_line(cli("batch", folder, "--k", K, "--out", folder, "--jobs", 1))
    assert "inside the output folder" in line


@pytest.mark.parametrize("command", [["analyze"], ["segment", "--clusters", 2], ["batch"]])
def test_a_folder_output_named_like_a_file_is_refused(tmp_path, command):
    write_mesh(tmp_path / "s.off", sphere(1).shape)
    line = one_error_line(cli(command[0], tmp_path / "s.off", *command[1:], "--k", K, "--out",
                              tmp_path / "o" / "star_result.npz"))
    assert "named like a file" in line and "--out" in line
    assert not (tmp_path / "o").exists()


@needs_viewer
def test_an_unknown_field_is_refused_before_the_analysis(tmp_path):
    write_mesh(tmp_path / "s.off", sphere(1).shape)
    line = one_error_line(cli("render", tmp_path / "s.off", "--k", K, "--field", "gisf:1", "--out",
                              tmp_path / "r.png", cache=tmp_path / "c"))
    assert "unknown field 'gisf:1'" in line and not (tmp_path / "c").exists()
