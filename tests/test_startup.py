"""Start-up: ``import gisif``, every command's ``--help``, ``--version`` and a refusal before the work load no
numerical module (timed in scripts/bench/bench_startup.py); every public name still imports."""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

import pytest

import gisif
from gisif.app import cli

#: Loaded only when a command or a function needs them.
HEAVY = ("numpy", "scipy", "igl", "plyfile", "meshio", "tqdm", "polyscope", "matplotlib", "potpourri3d")


def loaded_after(code: str) -> list[str]:
    """The heavy modules a fresh interpreter holds after running ``code``."""
    probe = f"import sys\n{code}\nprint('loaded:', *(m for m in {HEAVY!r} if m in sys.modules), file=sys.stderr)"
    run = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True)
    return run.stderr.splitlines()[-1].split()[1:]


@pytest.mark.parametrize("code", [
    "import gisif",
    "import gisif; gisif.GisifError, gisif.MissingExtraError, gisif.__version__",
    "from gisif.app.cli import main\ntry:\n    main(['--help'])\nexcept SystemExit:\n    pass",
    "from gisif.app.cli import main\ntry:\n    main(['--version'])\nexcept SystemExit:\n    pass",
])
def test_starting_loads_no_numerical_module(code):
    assert loaded_after(code) == []


def test_a_command_loads_what_it_needs():
    assert "numpy" in loaded_after("import gisif; gisif.Shape")
    assert {"numpy", "scipy", "igl"} <= set(loaded_after("from gisif import analyze"))


@pytest.mark.parametrize("name", gisif.__all__)
def test_every_public_name_imports(name):
    assert getattr(gisif, name) is getattr(gisif, name)
    assert name in dir(gisif)


def test_an_unknown_name_is_an_attribute_error():
    with pytest.raises(AttributeError, match="no attribute 'analyse'"):
        gisif.analyse  # noqa: B018


def test_from_import_star_gives_every_public_name():
    namespace = {}
    exec("from gisif import *", namespace)
    assert set(gisif.__all__) <= set(namespace)


COMMANDS = next(a for a in cli.build_parser()._actions if isinstance(a, argparse._SubParsersAction)).choices


def exited(argv: list[str]) -> str:
    """Code that runs ``gisif ARGV`` in a fresh interpreter and prints its exit status."""
    return (f"from gisif.app.cli import main\ntry:\n    status = main({argv!r})\nexcept SystemExit as exc:\n"
            "    status = exc.code\nprint('status', status)")


@pytest.mark.parametrize("name", list(COMMANDS))
def test_every_commands_help_loads_no_numerical_module(name):
    assert loaded_after(exited([name, "--help"])) == []


def refusals(folder: Path) -> list[list[str]]:
    """Commands refused before any shape data is read: an existing output, a bad option."""
    shape, npz, json = str(folder / "star.off"), str(folder / "old.npz"), str(folder / "old.json")
    return [["mirror", shape, "--out", npz], ["symmetries", shape, "--out", npz],
            ["orbits", shape, "--source", "0", "--out", json], ["groups", shape, "--out", json],
            ["evaluate", shape, "--symmetry", npz, "--out", json], ["analyze", shape, "--out", str(folder)],
            ["segment", shape, "--clusters", "2", "--out", str(folder)], ["perturb", shape, "--noise", "0.1", "--out",
                                                                            str(folder / "old.off")],
            ["synth", "star", "--out", str(folder / "old.off")], ["mirror", shape, "--k", "0", "--out", npz]]


def test_a_refusal_before_the_work_loads_no_numerical_module(tmp_path):
    for name in ("star.off", "old.npz", "old.json", "old.off", "star.npz", "star.json", "star.ply",
                 "star.segments.ply", "star.segments.npz"):
        (tmp_path / name).write_text("kept")
    for argv in refusals(tmp_path):
        probe = f"import sys\n{exited(argv)}\nprint('loaded:', *(m for m in {HEAVY!r} if m in sys.modules))"
        run = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True)
        assert run.stdout.splitlines()[-2:] == ["status 2", "loaded:"], (argv, run.stdout, run.stderr)
        assert "exists" in run.stderr or "must be" in run.stderr, (argv, run.stderr)
    assert all(path.read_text() == "kept" for path in tmp_path.iterdir() if path.is_file())
