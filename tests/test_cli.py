import json

import numpy as np
import pytest

from gisif.app.cli import main
from gisif.shapes.io import read_ply_fields

from .conftest import SYNTHETIC, shared_file


def run(capsys, *argv):
    status = main([str(a) for a in argv])
    captured = capsys.readouterr()
    return status, captured.out, captured.err


def check_outputs(out_dir, stem, n, k):
    data = np.load(out_dir / f"{stem}.npz")
    assert data["eigenvalues"].shape == (k,)
    assert data["eigenvectors"].shape == (n, k)
    assert data["mass"].shape == (n,)
    groups = data["groups"]
    assert groups.ndim == 2 and groups.shape[1] == 2 and groups.dtype.kind == "i"
    assert data["gisifs"].shape == (n, len(groups))
    m = data["sfe"].shape[1]
    assert data["sfe"].shape == (n, m)
    fields = read_ply_fields(out_dir / f"{stem}.ply")
    assert sum(name.startswith("gisif_") for name in fields) == len(groups)
    assert sum(name.startswith("sfe_") for name in fields) == m
    np.testing.assert_allclose(fields["gisif_001"], data["gisifs"][:, 1])
    summary = json.loads((out_dir / f"{stem}.json").read_text())
    assert summary["parameters"]["k"] == k
    assert summary["parameters"]["gisif_version"]
    assert set(summary["timings"]) >= {"operators", "spectrum", "groups", "gisifs", "embedding"}
    assert [g["multiplicity"] for g in summary["groups"]] == (groups[:, 1] - groups[:, 0]).tolist()
    return summary


def test_analyze_writes_npz_ply_json(tmp_path, capsys):
    status, out, _ = run(capsys, "analyze", SYNTHETIC / "star.off", "--k", 40, "--m", 10, "--select", "first",
                          "--out", tmp_path)
    assert status == 0
    assert "groups:" in out and "timings:" in out
    summary = check_outputs(tmp_path, "star", 1982, 40)
    assert summary["parameters"]["m_used"] == 10


def test_analyze_prints_a_summary_and_every_group_with_groups(tmp_path, capsys):
    status, out, _ = run(capsys, "analyze", SYNTHETIC / "star.off", "--k", 40, "--out", tmp_path / "a")
    groups = json.loads((tmp_path / "a" / "star.json").read_text())["groups"]
    assert status == 0 and len(groups) > 8
    report = [line for line in out.splitlines() if not line.startswith("wrote ")]
    assert len(report) == 3 and f"{len(groups)} groups" in report[0]
    assert report[1].count(" ×") == 8 and f"{len(groups) - 8} more; --groups lists every group" in report[1]
    status, out, _ = run(capsys, "analyze", SYNTHETIC / "star.off", "--k", 40, "--out", tmp_path / "b", "--groups")
    table = [line for line in out.splitlines() if line.split()[:1] and line.split()[0].isdigit()]
    assert status == 0 and [int(line.split()[0]) for line in table] == list(range(len(groups)))


def test_existing_results_are_kept_without_force(tmp_path, capsys):
    args = ["analyze", SYNTHETIC / "sphere.off", "--k", 10, "--m", 2, "--out", tmp_path]
    assert run(capsys, *args)[0] == 0
    before = (tmp_path / "sphere.npz").read_bytes()
    status, _, err = run(capsys, *args, "--eps", 0.5)
    assert status == 2 and "--force" in err and len(err.strip().splitlines()) == 1
    assert (tmp_path / "sphere.npz").read_bytes() == before
    assert run(capsys, *args, "--eps", 0.5, "--force")[0] == 0


def test_bad_input_is_one_line_and_status_2(tmp_path, capsys):
    bad = tmp_path / "bad.off"
    bad.write_text("OFF\n3 1 0\n0 0 0\n1 0 0\n")
    status, out, err = run(capsys, "analyze", bad, "--out", tmp_path / "o")
    assert status == 2
    assert err.startswith("gisif: error:") and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "o").exists() or not any((tmp_path / "o").iterdir())


def test_debug_shows_the_traceback(tmp_path):
    from gisif.errors import ShapeFileError

    with pytest.raises(ShapeFileError):
        main(["--debug", "analyze", str(tmp_path / "none.off")])


def test_too_large_k_is_a_clear_error(capsys, tmp_path):
    status, _, err = run(capsys, "analyze", SYNTHETIC / "sphere.off", "--k", 5000, "--out", tmp_path)
    assert status == 2 and "pass --k <= " in err


@pytest.mark.slow
def test_analyze_shared_faust(tmp_path, capsys):
    path = shared_file("meshes/faust_000.off")
    status, _, _ = run(capsys, "analyze", path, "--out", tmp_path)
    assert status == 0
    summary = check_outputs(tmp_path, "faust_000", 4999, 100)
    assert summary["parameters"]["m_used"] >= 15 and summary["parameters"]["eps"] == "auto"


def test_demo(tmp_path, capsys):
    status, out, _ = run(capsys, "demo", "--k", 30, "--m", 5, "--out", tmp_path)
    assert status == 0
    assert (tmp_path / "star.npz").is_file() and (tmp_path / "sphere.npz").is_file()
    assert "results are in" in out


def test_refine_k_out_of_range_is_refused_before_any_solve_and_the_value_used_is_recorded(tmp_path, capsys):
    """Issue 35, item 7: ``--refine-k`` beyond the shape was clamped silently, and no output recorded it."""
    from .runs import cli, one_error_line

    line = one_error_line(cli("mirror", SYNTHETIC / "bird.off", "--out", tmp_path / "m.npz", "--refine-k", 100000,
                              cache=tmp_path / "c"))
    assert "--refine-k 100000" in line and "--refine-k <=" in line
    assert not (tmp_path / "c").exists() and not (tmp_path / "m.npz").exists()
    assert main(["mirror", str(SYNTHETIC / "bird.off"), "--out", str(tmp_path / "m.npz"), "--refine-k", "60",
                 "--k", "30", "--json", "--no-cache"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["parameters"]["refine_k"] == 60 and summary["parameters"]["k"] == 30
    assert int(np.load(tmp_path / "m.npz")["refine_k"]) == 60


def test_evaluate_prints_a_headline_then_one_line_per_section(tmp_path, capsys):
    """Issue 38: a headline, sections in words, no empty values; the raw map is reported as the start."""
    status = main(["evaluate", str(SYNTHETIC / "bird.off"), "--symmetry", str(SYNTHETIC / "bird.off.symmetry.npz"),
                   "--k", "40", "--no-cache"])
    lines = capsys.readouterr().out.splitlines()
    assert status == 0 and lines[0].startswith("bird: refined mirror accepted; orbits precision")
    assert any(line.startswith("mirror, the start (raw SFD match):") for line in lines)
    assert all(line.strip() and not line.rstrip().endswith(":") for line in lines)
