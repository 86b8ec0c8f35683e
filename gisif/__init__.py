"""gisif: spectral Global Intrinsic Symmetry Invariant Functions for 3D shapes."""

from .version import __version__

from .errors import GisifError, InvalidShapeError, OutputExistsError, ParameterError, ShapeFileError, SolverError
from .shapes.shape import Shape
from .shapes.io import read_shape
from .analysis.pipeline import Analysis, analyze

__all__ = [
    "Analysis",
    "GisifError",
    "InvalidShapeError",
    "OutputExistsError",
    "ParameterError",
    "Shape",
    "ShapeFileError",
    "SolverError",
    "__version__",
    "analyze",
    "read_shape",
]
