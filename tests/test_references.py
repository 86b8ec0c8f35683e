"""Every ``gisif.x.y`` that a docstring, a docs page, the README or an example names exists."""

import importlib
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SOURCES = [*sorted((ROOT / "gisif").rglob("*.py")), *sorted((ROOT / "docs").rglob("*.md")), ROOT / "README.md",
           ROOT / "CHANGELOG.md", *sorted((ROOT / "examples").glob("*.py"))]
REFERENCE = re.compile(r"\bgisif(?:\.[A-Za-z_]\w*)+")
#: Parts that are no name: placeholders (``gisif.KIND``) and file suffixes (``gisif.git``).
NOT_NAMES = re.compile(r"^([A-Z]+|Thing|git|py|md|json|npz|ply|off|vtu|csv|png|txt)$")


def resolves(reference: str) -> bool:
    """Whether ``gisif.a.b.c`` is a module, or a name reached from the longest importable module prefix."""
    parts = reference.split(".")
    for cut in range(len(parts), 0, -1):
        try:
            found = importlib.import_module(".".join(parts[:cut]))
        except ImportError:
            continue
        try:
            for name in parts[cut:]:
                found = getattr(found, name)
        except AttributeError:
            return False
        return True
    return False


def references() -> list[tuple[str, str]]:
    found = set()
    for path in SOURCES:
        for reference in REFERENCE.findall(path.read_text(errors="replace")):
            if not any(NOT_NAMES.match(part) for part in reference.split(".")[1:]):
                found.add((str(path.relative_to(ROOT)), reference))
    return sorted(found)


def test_references_are_found():
    assert len(references()) > 50


@pytest.mark.parametrize("where, reference", references())
def test_every_named_module_or_function_exists(where, reference):
    assert resolves(reference), f"{where} names {reference}, which does not exist"
