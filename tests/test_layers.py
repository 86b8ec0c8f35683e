"""The package's layers: every import inside gisif points down (or stays in its own layer)."""

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "gisif"

#: Lowest first; a module may import from its own layer and the ones before it.
LAYERS = ("version", "errors", "checks", "array_checks", "system", "files", "npz", "threads", "linalg", "shapes",
          "spectral", "invariants", "symmetry", "analysis", "experiments", "synthetic", "app")
#: The package's front door and entry point sit above every layer.
TOP = ("__init__", "__main__")


def module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def package_of(path: Path) -> str:
    """The package that relative imports in ``path`` start from."""
    name = module_name(path)
    return name if path.name == "__init__.py" else name.rsplit(".", 1)[0]


def imported_modules(source: str, package: str):
    """(line, absolute module name) of every gisif import in ``source``, lazy ones included.

    ``from X import a`` counts as an import of ``X.a``: ``a`` is a submodule or a name of ``X``,
    in ``X``'s layer either way (``from .. import x`` reaches the front door's ``gisif.x``).
    """
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            yield from ((node.lineno, alias.name) for alias in node.names if alias.name.split(".")[0] == "gisif")
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                parts = package.split(".")
                target = ".".join(parts[:len(parts) - node.level + 1] + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if target.split(".")[0] == "gisif":
                yield from ((node.lineno, f"{target}.{alias.name}") for alias in node.names)


def layer(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "__init__"


def rank(module: str) -> int:
    name = layer(module)
    return len(LAYERS) if name in TOP or name not in LAYERS else LAYERS.index(name)


MODULES = sorted(p for p in PACKAGE.rglob("*.py") if "__pycache__" not in p.parts)


def test_every_module_is_in_a_layer():
    assert [p.name for p in MODULES if layer(module_name(p)) not in LAYERS + TOP] == []


@pytest.mark.parametrize("path", [p for p in MODULES if layer(module_name(p)) not in TOP],
                         ids=lambda p: str(p.relative_to(PACKAGE)))
def test_imports_point_down(path):
    own = rank(module_name(path))
    upward = [f"line {line}: {target}" for line, target in imported_modules(path.read_text(), package_of(path))
              if rank(target) > own]
    assert upward == [], f"{path.relative_to(PACKAGE.parent)} imports from a higher layer"


def test_the_check_sees_relative_and_lazy_imports():
    source = ("import numpy\nfrom .groups import a\n"
              "def f():\n    from ..symmetry.mirror import x\n    from .. import version\n")
    found = list(imported_modules(source, "gisif.invariants"))
    assert found == [(2, "gisif.invariants.groups.a"), (4, "gisif.symmetry.mirror.x"), (5, "gisif.version")]
    assert [rank(name) > rank("gisif.invariants.embedding") for _, name in found] == [False, True, False]


#: Modules that open windows, draw progress bars or reach other machines: applications only.
APPLICATION_ONLY = ("polyscope", "tqdm", "distributed", "matplotlib.pyplot")


@pytest.mark.parametrize("path", [p for p in MODULES if rank(module_name(p)) < LAYERS.index("app")],
                         ids=lambda p: str(p.relative_to(PACKAGE)))
def test_below_app_nothing_prints_or_opens_windows(path):
    tree = ast.parse(path.read_text())
    prints = [n.lineno for n in ast.walk(tree)
              if isinstance(n, ast.Call) and isinstance(n.func, ast.Name) and n.func.id == "print"]
    imported = [alias.name for n in ast.walk(tree) if isinstance(n, ast.Import) for alias in n.names]
    imported += [n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.module]
    assert prints == [] and [m for m in imported if m.startswith(APPLICATION_ONLY)] == []


def import_graph(paths) -> dict[str, set[str]]:
    """Module → the gisif modules it imports (``from X import a`` resolved to the module ``X.a`` where that is one,
    else ``X``), lazy imports included."""
    modules = {module_name(p) for p in paths}
    graph = {}
    for path in paths:
        targets = set()
        for _, target in imported_modules(path.read_text(), package_of(path)):
            while target and target not in modules:
                target = target.rpartition(".")[0]
            if target and target != module_name(path):
                targets.add(target)
        graph[module_name(path)] = targets
    return graph


def circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The import circles among modules of one folder: each as a path that returns to its start."""
    found, done = [], set()

    def visit(module, path):
        for target in sorted(graph.get(module, ())):
            if target.rpartition(".")[0] != module.rpartition(".")[0] or target.endswith("__init__"):
                continue
            if target in path:
                found.append(path[path.index(target):] + [target])
            elif target not in done:
                visit(target, path + [target])
        done.add(module)

    for module in sorted(graph):
        if module not in done:
            visit(module, [module])
    return found


def test_no_import_circle_inside_a_folder():
    """Within a folder, modules import one another one way only (a lower room never imports a higher one)."""
    assert circles(import_graph(MODULES)) == []


def test_the_circle_check_finds_a_circle():
    graph = {"gisif.spectral.spectrum": {"gisif.spectral.slicing"},
             "gisif.spectral.slicing": {"gisif.spectral.spectrum"},
             "gisif.spectral.cache": {"gisif.spectral.spectrum", "gisif.shapes.io"}}
    assert circles(graph) == [["gisif.spectral.spectrum", "gisif.spectral.slicing", "gisif.spectral.spectrum"]]


#: The rooms of gisif.symmetry, lowest first: a module imports from its own room and the ones before it (the
#: parameters, the SFD minima, the input, the functional-map toolkit, the mirror search, the group search, which
#: offers the mirror as a candidate, and the applications).
SYMMETRY_ROOMS = ("params", "minima", "inputs", "maps", "mirror", "group", "applications")


def symmetry_room(module: str) -> int | None:
    parts = module.split(".")
    if parts[:2] != ["gisif", "symmetry"] or len(parts) < 3:
        return None
    return SYMMETRY_ROOMS.index(parts[2]) if parts[2] in SYMMETRY_ROOMS else None


@pytest.mark.parametrize("path", [p for p in MODULES if symmetry_room(module_name(p)) is not None],
                         ids=lambda p: str(p.relative_to(PACKAGE)))
def test_symmetry_rooms_point_down(path):
    own = symmetry_room(module_name(path))
    upward = [f"line {line}: {target}" for line, target in imported_modules(path.read_text(), package_of(path))
              if (symmetry_room(target) or 0) > own]
    assert upward == [], f"{path.relative_to(PACKAGE.parent)} imports from a later room of gisif.symmetry"


def test_every_symmetry_module_is_in_a_room():
    inside = [p for p in MODULES if module_name(p).startswith("gisif.symmetry.")]
    assert inside and all(symmetry_room(module_name(p)) is not None for p in inside)
