"""Docstring examples that need an extra (or trimesh, pyFM) skip where it is not installed (the core-only run,
``make test-core``)."""

import importlib.util

import pytest

#: Doctest ids and the module of the extra each needs.
NEEDS = {"gisif.shapes.repair.repair": "pymeshlab", "gisif.synthetic.variants.remeshed": "pymeshlab",
         "gisif.analysis.adapters.from_trimesh": "trimesh", "gisif.analysis.adapters.to_trimesh": "trimesh",
         "gisif.analysis.adapters.from_pyfm": "pyFM", "gisif.analysis.adapters.to_pyfm": "pyFM",
         "gisif.app.figures.mark_colour": "matplotlib"}


def pytest_collection_modifyitems(items):
    for item in items:
        module = NEEDS.get(item.nodeid.rpartition("::")[2])
        if module and importlib.util.find_spec(module) is None:
            item.add_marker(pytest.mark.skip(reason=f"needs {module} (an extra)"))
