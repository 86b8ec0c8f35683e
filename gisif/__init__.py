"""gisif: spectral Global Intrinsic Symmetry Invariant Functions for 3D shapes.

The names here are the library: read a shape, ``analyze`` it, and ask the
``Analysis`` (``a.orbit(i)``, ``a.segment(k)``, ``a.mirror()``, ``a.hks()``) or
call the stage functions directly. The layers below (``gisif.shapes``,
``gisif.spectral``, ``gisif.invariants``, ``gisif.symmetry``, ``gisif.analysis``,
``gisif.experiments``, ``gisif.synthetic``, ``gisif.app``) hold the rest.

Examples
--------
>>> import gisif
>>> from gisif.synthetic import star
>>> a = gisif.analyze(star(1).shape, k=30)
>>> sorted(set(a.multiplicities.tolist()))  # D5h has irreducible representations of dimension 1 and 2
[1, 2]
"""

from .analysis.params import Params
from .analysis.pipeline import analyze, prepare, regroup
from .analysis.result import Analysis
from .analysis.saved import read_analysis, write_analysis
from .errors import (GisifError, GisifWarning, InvalidShapeError, OutputExistsError, ParameterError, ResourceError,
                     ShapeFileError, SolverError)
from .invariants.descriptors import adf, gisifs, hks, wks
from .invariants.embedding import sfd, sfe
from .invariants.groups import group_eigenvalues
from .invariants.multiplicity import auto_groups
from .shapes.io import read_shape, write_mesh
from .shapes.shape import Shape, validate
from .spectral.cache import SpectrumCache
from .spectral.operators import laplace_beltrami
from .spectral.spectrum import Spectrum, eigenpairs
from .symmetry.mirror import mirror_maps
from .symmetry.orbits import Orbit, neighbourhood_graph, symmetry_orbit
from .symmetry.symmetries import Symmetries, symmetries
from .symmetry.segmentation import segment, segment_analysis
from .version import __version__

__all__ = [
    # shapes
    "Shape", "read_shape", "write_mesh", "validate", "prepare",
    # the pipeline and its result
    "Params", "analyze", "regroup", "Analysis", "write_analysis", "read_analysis",
    # stages
    "laplace_beltrami", "eigenpairs", "Spectrum", "SpectrumCache", "group_eigenvalues", "auto_groups",
    "gisifs", "sfe", "sfd", "hks", "wks", "adf",
    # symmetry applications
    "symmetry_orbit", "Orbit", "neighbourhood_graph", "mirror_maps", "segment", "segment_analysis", "symmetries",
    "Symmetries",
    # errors and warnings
    "GisifError", "ShapeFileError", "InvalidShapeError", "SolverError", "ParameterError", "ResourceError",
    "OutputExistsError", "GisifWarning",
    "__version__",
]
