"""The README's install section against pyproject.toml: the extras table lists what each extra brings and every
command (the built wheel itself is checked by ``make package``, scripts/checks/check_package.py)."""

from __future__ import annotations

import argparse
import re
import tomllib

import pytest

from gisif.app.cli import build_parser

from .conftest import ROOT

PROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]


def extras_table() -> dict[str, tuple[set[str], str]]:
    """Per README row (``core`` for the first): the distributions it names and its ``for`` text."""
    text = (ROOT / "README.md").read_text()
    rows = re.search(r"\| extra \| brings \| for \|\n\|[-|]+\|\n((?:\|.*\|\n)+)", text).group(1)
    table = {}
    for row in rows.splitlines():
        extra, brings, used = (cell.strip() for cell in row.strip("|").split("|"))
        table["core" if extra == "(core)" else extra.strip("`")] = ({b.strip() for b in brings.split(",")}, used)
    return table


def names(requirements: list[str]) -> set[str]:
    """Distribution names of requirement strings, with their extras (``dask[distributed]``)."""
    return {re.match(r"[A-Za-z0-9_.\-]+(\[[a-z,]+\])?", r).group(0) for r in requirements}


def test_the_extras_table_lists_what_each_extra_brings():
    table = extras_table()
    optional = {extra: names(reqs) for extra, reqs in PROJECT["optional-dependencies"].items()
                if extra not in ("all", "bench", "test", "lint")}
    assert {extra: brings for extra, (brings, _) in table.items()} == {"core": names(PROJECT["dependencies"]),
                                                                      **optional}


def test_the_extras_table_names_every_command():
    listed = {word for _, used in extras_table().values() for word in re.findall(r"`([a-z -]+)", used)
              for word in word.split() if not word.startswith("-")}
    commands = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction)).choices
    assert set(commands) <= listed


def test_all_is_every_user_extra():
    (everything,) = PROJECT["optional-dependencies"]["all"]
    assert set(re.fullmatch(r"gisif\[(.*)\]", everything).group(1).split(",")) == set(extras_table()) - {"core"}


def test_citation_file_names_this_version_and_the_paper():
    import gisif

    yaml = pytest.importorskip("yaml", reason="PyYAML comes with the batch extra (dask)")

    cff = yaml.safe_load((ROOT / "CITATION.cff").read_text())
    assert cff["cff-version"] == "1.2.0" and cff["version"] == gisif.__version__
    assert {"message", "title", "authors", "license"} <= set(cff) and cff["license"] == PROJECT["license"]
    paper = cff["preferred-citation"]
    assert paper["year"] == 2014 and [a["family-names"] for a in paper["authors"]] == ["Wang", "Simari", "Su", "Zhang"]


def test_the_changelog_has_this_version():
    import gisif

    text = (ROOT / "CHANGELOG.md").read_text()
    assert "## [Unreleased]" in text and f"## [{gisif.__version__}]" in text
