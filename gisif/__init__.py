"""gisif: spectral Global Intrinsic Symmetry Invariant Functions for 3D shapes."""

__version__ = "0.1.0"

from .errors import GisifError, InvalidShapeError, OutputExistsError, ParameterError, ShapeFileError, SolverError
from .shape import Shape
from .io import read_shape
from .pipeline import Analysis, analyze
from .symmetry_group import Symmetries, symmetries

__all__ = [
    "Analysis",
    "GisifError",
    "InvalidShapeError",
    "OutputExistsError",
    "ParameterError",
    "Shape",
    "ShapeFileError",
    "SolverError",
    "Symmetries",
    "__version__",
    "analyze",
    "read_shape",
    "symmetries",
]
