"""Start-up: ``import gisif``, ``gisif --help`` and ``--version`` load no numerical module (timed in
scripts/bench/bench_startup.py); every public name still imports; the placeholder commands say what their modules
say."""

from __future__ import annotations

import importlib
import subprocess
import sys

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


@pytest.mark.parametrize("name", list(cli.COMMANDS))
def test_each_placeholder_says_what_its_command_says(name):
    module, summary = cli.COMMANDS[name]
    run = getattr(importlib.import_module(f"gisif.app.cli.{module}"), f"run_{name}")
    first = run.__doc__.partition("\n\n")[0].strip().rstrip(".")
    assert summary == first[0].lower() + first[1:]


def test_the_lazy_parser_has_every_command_in_order():
    full, lazy = cli.build_parser(), cli.build_parser(["analyze", "x.off"])
    names = [list(p._subparsers._group_actions[0].choices) for p in (full, lazy)]
    assert names == [list(cli.COMMANDS)] * 2
    assert lazy.parse_args(["analyze", "x.off", "--k", "7"]).k == 7
