"""Every command and library snippet of the README, taken from its code blocks.

``python`` blocks run as they are, ``sh`` lines that are concrete ``gisif`` commands run as they are (in a
folder that has the clone's ``data_synthetic/``); synopsis lines (``gisif analyze SHAPE [--out DIR] ...``)
must name a command and only options it has; ``make`` lines must name a Makefile target; the install lines
are run as written by ``make package`` (scripts/checks/check_package.py, ``readme_install_lines``).
"""

from __future__ import annotations

import argparse
import importlib.util
import re
import shlex
import sys

import pytest

from gisif.app.cli import build_parser, main

from .conftest import ROOT

README = (ROOT / "README.md").read_text()
#: A word of a synopsis line that stands for a value: SHAPE, DIR, FILE.npz, A.vts, INPUTS..., I.
PLACEHOLDER = re.compile(r"[A-Z][A-Z0-9_]*(\.\w+)*(\.\.\.)?")


def blocks(language: str) -> list[str]:
    """The README's fenced code blocks in ``language``."""
    return re.findall(rf"^```{language}\n(.*?)^```", README, flags=re.M | re.S)


def commands(language: str = "sh") -> list[str]:
    """Every line of the ``sh`` blocks, comments dropped."""
    return [re.sub(r"\s+#.*$", "", line).strip() for block in blocks(language) for line in block.splitlines()
            if line.strip()]


def is_synopsis(line: str) -> bool:
    """Whether a ``gisif`` line shows a command's form (placeholders, ``[optional]``, ``a|b``) rather than a call."""
    return any(PLACEHOLDER.fullmatch(word.strip("[]()")) or set(word) & set("[]()|") for word in line.split()[2:])


CONCRETE = [line for line in commands() if line.startswith("gisif ") and not is_synopsis(line)]
SYNOPSES = [line for line in commands() if line.startswith("gisif ") and is_synopsis(line)]


def check_package():
    spec = importlib.util.spec_from_file_location("check_package", ROOT / "scripts" / "checks" / "check_package.py")
    path = list(sys.path)
    try:
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)  # it puts scripts/ on sys.path, for scripts/common.py
    finally:
        sys.path[:] = path
    return module


def test_every_line_is_a_kind_this_file_checks():
    install = check_package().readme_install_lines(README)
    other = [line for line in commands() if not line.startswith(("gisif ", "make ")) and line not in install]
    assert other == [] and install and CONCRETE and SYNOPSES


def test_make_lines_name_makefile_targets():
    makefile = (ROOT / "Makefile").read_text()
    targets = [line.split()[1] for line in commands() if line.startswith("make ")]
    assert targets and [t for t in targets if not re.search(rf"^{re.escape(t)}:", makefile, flags=re.M)] == []


def subcommands() -> dict[str, argparse.ArgumentParser]:
    action = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    return dict(action.choices)


@pytest.mark.parametrize("line", SYNOPSES, ids=lambda line: line.split()[1])
def test_synopsis_lines_name_real_options(line):
    words = line.split()
    parser = subcommands()[words[1]]
    known = {option for action in parser._actions for option in action.option_strings}
    options = {word.strip("[]()|").split("=")[0] for word in words[2:] if word.lstrip("[(|").startswith("--")}
    assert options - known == set(), f"'gisif {words[1]}' has no {sorted(options - known)}"
    listed = {part for word in words[2:] if "|" in word and not word.lstrip("[(").startswith("-")
              for part in word.strip("[]()").split("|") if part}  # ``ply|vtu``, ``info|clear``: choices
    assert listed <= {choice for action in parser._actions for choice in (action.choices or ())}


@pytest.mark.slow
@pytest.mark.parametrize("line", CONCRETE, ids=lambda line: line.split()[1])
def test_concrete_commands_run_as_written_twice(line, tmp_path, monkeypatch, capsys):
    if line.split()[1] in ("render", "view") and importlib.util.find_spec("polyscope") is None:
        pytest.skip("needs the viewer extra")
    monkeypatch.chdir(tmp_path)
    (tmp_path / "data_synthetic").symlink_to(ROOT / "data_synthetic")
    for run in ("first", "again"):  # as a reader runs them after make demo, or twice
        status = main(shlex.split(line)[1:])
        err = capsys.readouterr().err
        if status == 2 and "EGL" in err:
            pytest.skip("no EGL")
        assert status == 0, f"{run}: {err}"


@pytest.mark.slow
@pytest.mark.parametrize("index", range(len(blocks("python"))))
def test_python_snippets_run_as_written(index, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "data_synthetic").symlink_to(ROOT / "data_synthetic")
    exec(compile(blocks("python")[index], f"README.md python block {index}", "exec"), {})
