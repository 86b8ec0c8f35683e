"""The command line behaves: --quiet and --json everywhere, help for every option, one-line errors for missing
extras and displays, progress on stderr, pictures the right way up."""

import argparse
import json
import sys
from pathlib import Path

import numpy as np
import pytest

from gisif.app.cli import build_parser, main

from .conftest import SYNTHETIC, needs_perturb, needs_viewer, shared_file

STAR = str(SYNTHETIC / "star.off")
ANALYSIS = ["--k", "30"]


def invocations(tmp):
    """A cheap run of every command that works without a display (name, argv, needs)."""
    return [
        ("analyze", ["analyze", STAR, *ANALYSIS, "--out", tmp / "a"], None),
        ("groups", ["groups", STAR, *ANALYSIS], None),
        ("demo", ["demo", "--k", "20", "--m", "4", "--out", tmp / "d"], None),
        ("orbits", ["orbits", STAR, *ANALYSIS, "--source", "100", "--out", tmp / "o.json"], None),
        ("segment", ["segment", STAR, *ANALYSIS, "--clusters", "4", "--out", tmp / "s"], None),
        ("mirror", ["mirror", str(SYNTHETIC / "creature.off"), *ANALYSIS, "--refine-k", "40",
                    "--out", tmp / "m.npz"], None),
        ("symmetries", ["symmetries", str(SYNTHETIC / "cup.off"), "--k", "40", "--refine-k", "40",
                        "--out", tmp / "g.npz"], None),
        ("evaluate", ["evaluate", STAR, *ANALYSIS, "--symmetry", str(SYNTHETIC / "star.off.symmetry.npz"),
                      "--sources", "3"], None),
        ("synth", ["synth", "wheel", "--resolution", "1", "--out", tmp / "w.off"], None),
        ("perturb", ["perturb", str(SYNTHETIC / "creature.off"), "--noise", "0.1", "--out", tmp / "p.off"], None),
        ("batch", ["batch", str(SYNTHETIC / "wheel.off"), *ANALYSIS, "--jobs", "1", "--out", tmp / "b"], None),
        ("repair", ["repair", str(SYNTHETIC / "cone.off"), "--out", tmp / "r.off"], needs_perturb),
        ("render", ["render", STAR, *ANALYSIS, "--field", "gisif:1", "--width", "64", "--height", "64",
                    "--out", tmp / "r.png"], needs_viewer),
    ]


def _cases():
    from pathlib import Path

    return [pytest.param(name, marks=mark) if mark else name for name, _, mark in invocations(Path("."))]


def run(capsys, argv):
    status = main([str(a) for a in argv])
    captured = capsys.readouterr()
    return status, captured.out, captured.err


@pytest.mark.parametrize("name", _cases())
def test_every_command_has_quiet_and_one_json_contract(name, tmp_path, capsys):
    argv = next(argv for n, argv, _ in invocations(tmp_path) if n == name)
    status, out, err = run(capsys, [*argv, "--quiet"])
    if status == 2 and "EGL" in err:
        pytest.skip("no EGL")
    assert (status, out) == (0, "")
    status, out, _ = run(capsys, [*argv, "--json", "--force"])
    assert status == 0
    summary = json.loads(out)
    assert list(summary)[:3] == ["command", "shape", "files"] and summary["command"] == name
    shape = argv[1] if name not in ("demo", "synth", "batch") else None
    assert summary["shape"] == (None if shape is None else str(shape))
    assert all(isinstance(path, str) and Path(path).is_file() for path in summary["files"])
    assert (summary["files"] == []) == (name in ("groups", "evaluate"))


def test_cache_speaks_the_same_json(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("GISIF_CACHE_DIR", str(tmp_path / "c"))
    for action in ("info", "clear"):
        status, out, _ = run(capsys, ["cache", action, "--json"])
        summary = json.loads(out)
        assert status == 0 and list(summary)[:3] == ["command", "shape", "files"] and summary["action"] == action


def test_json_is_a_flag_before_the_shape_and_json_out_writes_a_file(tmp_path, capsys):
    status, out, _ = run(capsys, ["groups", "--json", STAR, *ANALYSIS])
    assert status == 0 and json.loads(out)["shape"] == STAR
    for option in ([f"--json={tmp_path / 'a.json'}"], ["--json-out", tmp_path / "b.json"]):
        status, out, _ = run(capsys, ["segment", STAR, *ANALYSIS, "--clusters", "3", "--out", tmp_path, *option,
                                      "--force"])
        assert status == 0 and "3 segments" in out and "wrote" in out
    a, b = (json.loads((tmp_path / name).read_text()) for name in ("a.json", "b.json"))
    assert a["sizes"] == b["sizes"] and a["files"] == b["files"]


def test_threads_only_where_numerical_stages_run():
    with_threads = {path.split()[-1] for path, parser in _parsers(build_parser())
                    if any("--threads" in action.option_strings for action in parser._actions)}
    assert with_threads.isdisjoint({"synth", "cache", "repair", "perturb"}) and {"analyze", "batch"} <= with_threads


def _parsers(parser, path="gisif"):
    yield path, parser
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield from _parsers(sub, f"{path} {name}")


def test_every_option_has_help_text():
    missing = [f"{path} {action.option_strings or action.dest}" for path, parser in _parsers(build_parser())
               for action in parser._actions
               if not isinstance(action, argparse._SubParsersAction) and not action.help]
    assert missing == []


@pytest.mark.parametrize("argv, extra", [
    (["render", STAR, "--field", "gisif:1", "--out", "x.png"], "viewer"),
    (["view", STAR], "viewer"),
    (["perturb", STAR, "--remesh", "--out", "x.off"], "perturb"),
    (["analyze", STAR, "--repair"], "perturb"),
    (["batch", STAR, "--dask-workers", "2", "--out", "b"], "batch"),
])
def test_a_missing_extra_is_one_line_and_status_2(argv, extra, capsys, monkeypatch, tmp_path):
    monkeypatch.chdir(tmp_path)
    for module in ("polyscope", "matplotlib", "pymeshlab", "distributed"):
        monkeypatch.setitem(sys.modules, module, None)  # import fails as if not installed
    status, out, err = run(capsys, argv)
    what = " ".join(argv[:1] + [a for a in argv[2:] if a in ("--remesh", "--repair")])
    assert status == 2 and out == "" and list(tmp_path.iterdir()) == []
    assert err.startswith(f"gisif: error: 'gisif {what}") and len(err.splitlines()) == 1
    assert f"needs the {extra} extra: pip install 'gisif[{extra}]'" in err


@needs_viewer
def test_view_without_a_display_is_one_line_and_status_2(capsys, monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.setattr(sys, "platform", "linux")
    status, out, err = run(capsys, ["view", STAR, *ANALYSIS])
    assert status == 2 and out == ""
    assert err.startswith("gisif: error: the viewer needs a display") and len(err.splitlines()) == 1


def test_slow_commands_show_progress_on_stderr_unless_quiet(tmp_path, capsys):
    argv = ["mirror", str(SYNTHETIC / "creature.off"), *ANALYSIS, "--refine-k", "40", "--out", tmp_path / "m.npz"]
    status, out, err = run(capsys, argv)
    assert status == 0 and "gisif mirror creature" in err and "gisif mirror" not in out
    status, _, err = run(capsys, [*argv, "--force", "--quiet"])
    assert status == 0 and err == ""


@needs_viewer
def test_render_prints_nothing_from_polyscope_on_stdout(tmp_path, capfd, monkeypatch):
    monkeypatch.chdir(tmp_path)
    status = main(["render", STAR, *ANALYSIS, "--field", "z", "--up", "z", "--width", "64", "--height", "64",
                   "--out", str(tmp_path / "r.png")])
    out, err = capfd.readouterr()
    if status == 2 and "EGL" in err:
        pytest.skip("no EGL")
    assert status == 0 and out == f"wrote {tmp_path / 'r.png'}\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.png"]  # no imgui.ini


@pytest.mark.parametrize("name, up", [("meshes/faust_000.off", 1), ("meshes/tosca_cat0.off", 2),
                                      ("meshes/tosca_dog0.off", 2), ("meshes/tosca_michael3.off", 2)])
def test_auto_up_axis_of_shared_shapes(name, up):
    from gisif.app.viewer import up_axis, upright

    V = read_V(shared_file(name))
    assert up_axis(V) == (up, 1.0)
    np.testing.assert_array_equal(upright(V, "auto")[:, 1], V[:, up])


def read_V(path):
    from gisif.shapes.io import read_shape

    return read_shape(path).V


def test_the_core_imports_and_analyzes_without_any_extra(tmp_path):
    """Every module imports, and ``gisif analyze`` runs, with the extras' modules unimportable (a core install)."""
    import subprocess

    code = f"""
import pkgutil, sys
for module in ("polyscope", "matplotlib", "pymeshlab", "distributed", "dask", "sklearn"):
    sys.modules[module] = None
import gisif
for info in pkgutil.walk_packages(gisif.__path__, "gisif."):
    if not info.name.endswith("__main__"):
        __import__(info.name)
from gisif.app.cli import main
sys.exit(main(["analyze", {STAR!r}, "--k", "20", "--out", {str(tmp_path)!r}, "--quiet"]))
"""
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert done.stdout == "" and (tmp_path / "star.ply").is_file()
