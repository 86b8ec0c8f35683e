"""gisif: spectral Global Intrinsic Symmetry Invariant Functions for 3D shapes.

The names here are the library: read a shape, ``analyze`` it, and ask the
``Analysis`` (``a.orbit(i)``, ``a.segment(k)``, ``a.mirror()``, ``a.hks()``) or
call the stage functions directly. The layers below (``gisif.shapes``,
``gisif.spectral``, ``gisif.invariants``, ``gisif.symmetry``, ``gisif.analysis``,
``gisif.experiments``, ``gisif.synthetic``, ``gisif.app``) hold the rest.

``import gisif`` loads none of them: each name is imported from its module when
it is first used (numpy, scipy and libigl with it), so that the command line
starts at once.

Examples
--------
>>> import gisif
>>> from gisif.synthetic import star
>>> a = gisif.analyze(star(1).shape, k=30)
>>> sorted(set(a.multiplicities.tolist()))  # D5h has irreducible representations of dimension 1 and 2
[1, 2]
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

from .errors import (ArgumentTypeError, GisifError, GisifWarning, InvalidShapeError, MissingExtraError,
                     OutputExistsError, ParameterError, ResourceError, ShapeFileError, SolverError)
from .version import __version__

#: Each public name and the module (below ``gisif``) it is imported from when first used.
_LAZY = {
    # shapes
    "Shape": "shapes.shape", "validate": "shapes.validation", "read_shape": "shapes.io", "write_mesh": "shapes.io",
    "from_trimesh": "analysis.adapters", "to_trimesh": "analysis.adapters", "from_pyfm": "analysis.adapters",
    "to_pyfm": "analysis.adapters",
    # the pipeline and its result
    "Params": "analysis.params", "analyze": "analysis.pipeline", "prepare": "analysis.pipeline",
    "regroup": "analysis.pipeline", "Analysis": "analysis.result", "write_analysis": "analysis.saved",
    "read_analysis": "analysis.saved",
    # stages
    "laplace_beltrami": "spectral.operators", "stiffness_and_mass": "spectral.operators",
    "eigenpairs": "spectral.spectrum", "Spectrum": "spectral.spectrum", "SpectrumCache": "spectral.cache",
    "group_eigenvalues": "invariants.groups", "auto_groups": "invariants.multiplicity",
    "gisifs": "invariants.descriptors", "hks": "invariants.descriptors", "wks": "invariants.descriptors",
    "adf": "invariants.descriptors", "sfe": "invariants.embedding", "sfd": "invariants.embedding",
    # symmetry
    "symmetry_orbit": "symmetry.applications.orbits", "Orbit": "symmetry.applications.orbits",
    "neighbourhood_graph": "symmetry.minima", "mirror_maps": "symmetry.mirror",
    "segment": "symmetry.applications.segmentation", "segment_analysis": "symmetry.applications.segmentation",
    "symmetries": "symmetry.group", "Symmetries": "symmetry.group", "SymmetryParams": "symmetry.params",
}

#: The layers (and ``threads``, the thread policy), imported as ``gisif.NAME`` on first use too.
_SUBPACKAGES = ("threads", "shapes", "spectral", "invariants", "symmetry", "analysis", "experiments", "synthetic",
                "app")

__all__ = [*_LAZY, "GisifError", "ShapeFileError", "InvalidShapeError", "SolverError", "ParameterError",
           "ArgumentTypeError", "ResourceError", "OutputExistsError", "MissingExtraError", "GisifWarning",
           "__version__"]


def __getattr__(name: str):
    """Import a public name (or a layer) from its module on first use (PEP 562) and keep it here."""
    if name in _SUBPACKAGES:
        return importlib.import_module(f".{name}", __name__)
    if name not in _LAZY:
        raise AttributeError(f"module 'gisif' has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))


if TYPE_CHECKING:  # what type checkers and IDEs see; at run time ``__getattr__`` imports each name
    from .analysis.adapters import from_pyfm, from_trimesh, to_pyfm, to_trimesh
    from .analysis.params import Params
    from .analysis.pipeline import analyze, prepare, regroup
    from .analysis.result import Analysis
    from .analysis.saved import read_analysis, write_analysis
    from .invariants.descriptors import adf, gisifs, hks, wks
    from .invariants.embedding import sfd, sfe
    from .invariants.groups import group_eigenvalues
    from .invariants.multiplicity import auto_groups
    from .shapes.io import read_shape, write_mesh
    from .shapes.shape import Shape
    from .shapes.validation import validate
    from .spectral.cache import SpectrumCache
    from .spectral.operators import laplace_beltrami, stiffness_and_mass
    from .spectral.spectrum import Spectrum, eigenpairs
    from .symmetry.params import SymmetryParams
    from .symmetry.mirror import mirror_maps
    from .symmetry.applications.orbits import Orbit, symmetry_orbit
    from .symmetry.minima import neighbourhood_graph
    from .symmetry.applications.segmentation import segment, segment_analysis
    from .symmetry.group import Symmetries, symmetries
