"""The ``Shape`` value: a triangle mesh (V, F) or a point cloud (P, F=None)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..checks import file_stem
from ..errors import ArgumentTypeError, InvalidShapeError, ParameterError, named

#: Larger coordinates would overflow squared areas (~coordinate⁴) in double precision.
MAX_COORDINATE = 1e50


def _first_ids(mask: np.ndarray, count: int = 5) -> str:
    ids = np.flatnonzero(mask)[:count]
    return ", ".join(str(int(i)) for i in ids)


def compact_repr(kind: str, **parts) -> str:
    """``<gisif.KIND(part=..., ...)>`` on one line: arrays by their shape, floats to 4 digits, the rest by repr.

    The repr of gisif's values (``Shape``, ``Spectrum``, ``Symmetries``), in the manner of trimesh's
    ``<trimesh.Trimesh(vertices.shape=(4999, 3), faces.shape=(9994, 3))>``.

    Examples
    --------
    >>> compact_repr("Thing", name="x", V=np.zeros((4, 3)), F=None, area=0.123456)
    "<gisif.Thing(name='x', V.shape=(4, 3), F=None, area=0.1235)>"
    """
    shown = [f"{key}.shape={value.shape}" if isinstance(value, np.ndarray)
             else f"{key}={value:.4g}" if isinstance(value, float) else f"{key}={value!r}"
             for key, value in parts.items()]
    return f"<gisif.{kind}({', '.join(shown)})>"


@dataclass(frozen=True, eq=False)
class Shape:
    """A closed surface sampled as a triangle mesh or as a point cloud.

    Parameters
    ----------
    V : (n, 3) array_like of float
        Vertex (or point) positions; stored as float64.
    F : (m, 3) array_like of int, optional
        Triangles as 0-based vertex ids; ``None`` for a point cloud.
    name : str
        A label used for output file names and reports.
    normals : (n, 3) array_like of float, optional
        Per-point normals (point clouds may carry them).
    source_ids : (n,) array_like of int, optional
        For a shape derived from another (a component, a repaired mesh): the id
        of each vertex in the original, so results can be mapped back.

    Raises
    ------
    InvalidShapeError
        If the arrays have the wrong shape, contain NaN/inf, or faces index
        vertices that do not exist.

    Examples
    --------
    >>> import numpy as np
    >>> from gisif.shapes.shape import Shape
    >>> V = np.array([[0., 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]])
    >>> F = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    >>> Shape(V, F, "tetra").n_vertices
    4
    >>> Shape(V, F, "tetra")
    <gisif.Shape(name='tetra', V.shape=(4, 3), F.shape=(4, 3))>
    """

    V: np.ndarray
    F: np.ndarray | None = None
    name: str = "shape"
    normals: np.ndarray | None = field(default=None, repr=False)
    source_ids: np.ndarray | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        file_stem(self.name)
        V = _real_array(self.V, "vertices", self.name)
        if V.ndim != 2 or V.shape[1] != 3:
            raise InvalidShapeError(f"{self.name}: vertices must be an (n, 3) array, got shape {V.shape}")
        if len(V) == 0:
            raise InvalidShapeError(f"{self.name}: the shape has no vertices")
        bad = ~np.isfinite(V).all(axis=1)
        if bad.any():
            raise InvalidShapeError(
                f"{self.name}: {int(bad.sum())} vertices have NaN or infinite coordinates "
                f"(first ids: {_first_ids(bad)}); fix or remove them before analysis"
            )
        huge = np.abs(V).max(axis=1) > MAX_COORDINATE
        if huge.any():
            raise InvalidShapeError(
                f"{self.name}: {int(huge.sum())} vertices have coordinates beyond {MAX_COORDINATE:.0e} "
                f"(first ids: {_first_ids(huge)}); rescale the shape"
            )
        V.setflags(write=False)
        object.__setattr__(self, "V", V)
        if self.F is not None:
            object.__setattr__(self, "F", _checked_faces(self.F, len(V), self.name))
        if self.normals is not None:
            N = np.ascontiguousarray(self.normals, dtype=np.float64)
            if N.shape != V.shape:
                raise InvalidShapeError(f"{self.name}: normals have shape {N.shape}, vertices {V.shape}")
            N.setflags(write=False)
            object.__setattr__(self, "normals", N)
        if self.source_ids is not None:
            ids = np.ascontiguousarray(self.source_ids, dtype=np.int64)
            if ids.shape != (len(V),):
                raise InvalidShapeError(f"{self.name}: source_ids has shape {ids.shape}, expected ({len(V)},)")
            ids.setflags(write=False)
            object.__setattr__(self, "source_ids", ids)

    def __repr__(self) -> str:
        return compact_repr("Shape", name=self.name, V=self.V, F=self.F)

    @property
    def n_vertices(self) -> int:
        """Number of vertices (or points)."""
        return len(self.V)

    @property
    def is_point_cloud(self) -> bool:
        """True when the shape has no faces."""
        return self.F is None

    @property
    def diameter(self) -> float:
        """Length of the bounding-box diagonal."""
        return float(np.linalg.norm(self.V.max(axis=0) - self.V.min(axis=0)))

    def subset(self, keep: np.ndarray, name: str | None = None) -> "Shape":
        """The sub-mesh on the vertices ``keep`` (ids, in order) and the faces among them.

        ``source_ids`` of the result point back to this shape's own source ids.

        Examples
        --------
        >>> import numpy as np
        >>> cloud = Shape(np.eye(3))
        >>> cloud.subset(np.array([1, 2])).source_ids.tolist()
        [1, 2]
        """
        keep = np.asarray(keep, dtype=np.int64)
        new_id = np.full(self.n_vertices, -1)
        new_id[keep] = np.arange(len(keep))
        F = None
        if self.F is not None:
            inside = (new_id[self.F] >= 0).all(axis=1)
            F = new_id[self.F[inside]]
        origin = keep if self.source_ids is None else self.source_ids[keep]
        normals = None if self.normals is None else self.normals[keep]
        return Shape(self.V[keep], F, name or self.name, normals, origin)


def as_shape(shape, F=None, name: str | None = None) -> Shape:
    """A ``Shape`` as given (renamed with ``name``), or one made of vertex (and face) arrays.

    Parameters
    ----------
    shape : Shape or (n, 3) array_like
        The shape, or its vertex positions.
    F : (m, 3) array_like of int, optional
        Triangles, when ``shape`` is a vertex array; without them the vertices are a point cloud.
    name : str, optional
        The name of the result (``"shape"`` for arrays when not given).

    Examples
    --------
    >>> V = np.array([[0., 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]])
    >>> as_shape(V, [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]], name="tetra")
    <gisif.Shape(name='tetra', V.shape=(4, 3), F.shape=(4, 3))>
    >>> as_shape(V).is_point_cloud
    True
    """
    if name is not None and not isinstance(name, str):
        raise ParameterError(f"{named('name')} = {name!r} must be a string")
    if isinstance(shape, Shape):
        if F is not None:
            raise ParameterError("F was given with a Shape, which has its own faces; pass either a Shape or V and F",
                                 arguments=("F",))
        return shape if name in (None, shape.name) else Shape(shape.V, shape.F, name, shape.normals, shape.source_ids)
    if shape is None or isinstance(shape, (str, bytes)):
        raise ArgumentTypeError(f"{named('shape')} = {shape!r} must be a Shape or an (n, 3) array of vertices "
                                f"(with F for a "
                                "mesh); read a file with gisif.read_shape")
    return Shape(shape, F, name or "shape")


def vertex_id(value, n: int, argument: str = "source") -> int:
    """``value`` as a vertex id of a shape with ``n`` vertices; refused with a ``ParameterError`` naming ``argument``.

    A negative id, one beyond the last vertex, a float, a bool or a string is refused (numpy integers are ids).

    Examples
    --------
    >>> vertex_id(np.int64(3), 10)
    3
    >>> vertex_id(-1, 10)
    Traceback (most recent call last):
    ...
    gisif.errors.ParameterError: source = -1 is not a vertex id; pass an integer in 0..9
    """
    integral = isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))
    if not integral or not 0 <= value < n:
        raise ParameterError(f"{named(argument)} = {value!r} is not a vertex id; pass an integer in 0..{n - 1}")
    return int(value)


def _real_array(values, what: str, name: str) -> np.ndarray:
    """``values`` as a contiguous float64 array; complex, non-numeric or ragged input is an ``InvalidShapeError``."""
    try:
        array = np.asarray(values)
    except ValueError:
        array = np.empty(0, dtype=object)
    if array.dtype.kind not in "biuf":
        raise InvalidShapeError(f"{name}: {what} must be real numbers, got {array.dtype} "
                                f"({type(values).__name__}); for a mesh pass V and F separately")
    return np.ascontiguousarray(array, dtype=np.float64)


def _checked_faces(F, n_vertices: int, name: str) -> np.ndarray:
    try:
        F = np.asarray(F)
    except (ValueError, TypeError):
        raise InvalidShapeError(f"{name}: faces must be an (m, 3) array of triangles; got rows of different "
                                "lengths") from None
    if F.dtype.kind not in "biuf":
        raise InvalidShapeError(f"{name}: face indices must be integers, got {F.dtype}")
    if F.size == 0:
        raise InvalidShapeError(f"{name}: the mesh has no faces; to analyze its vertices use it as a point cloud")
    if F.ndim != 2 or F.shape[1] != 3:
        raise InvalidShapeError(
            f"{name}: faces must be an (m, 3) array of triangles, got shape {F.shape}; triangulate the mesh first"
        )
    if not np.issubdtype(F.dtype, np.integer):
        if not np.all(np.isfinite(F)) or np.any(F != np.round(F)):
            raise InvalidShapeError(f"{name}: face indices must be integers")
    if F.size and (F.min() < 0 or F.max() >= n_vertices):  # before the cast: a huge id must not wrap around
        rows = ((F < 0) | (F >= n_vertices)).any(axis=1)
        raise InvalidShapeError(
            f"{name}: {int(rows.sum())} faces reference vertex ids outside 0..{n_vertices - 1} "
            f"(first faces: {_first_ids(rows)}); the file is corrupt or truncated"
        )
    F = np.ascontiguousarray(F, dtype=np.int64)
    F.setflags(write=False)
    return F


#: Shapes whose largest coordinate lies outside ``[2^-SCALE_BAND, 2^SCALE_BAND]`` are analyzed scaled.
SCALE_BAND = 20


def scale_exponent(V: np.ndarray) -> int:
    """The power of two ``e`` that ``unit_scaled`` divides by: 0 for ordinary sizes, else that of the largest
    coordinate.

    The method is scale-invariant up to known factors (λ ∝ c⁻², mass ∝ c², φ ∝ c⁻¹ for
    ``V → cV``); a power of two scales every coordinate exactly, so exact symmetries stay exact.

    Examples
    --------
    >>> scale_exponent(np.array([[1.0, 2, 3]])), scale_exponent(np.array([[1e-150, 0, 0]]))
    (0, -498)
    """
    largest = float(np.abs(V).max())
    if largest == 0 or 2.0**-SCALE_BAND <= largest <= 2.0**SCALE_BAND:
        return 0
    return int(np.frexp(largest)[1])


def unit_scaled(shape: Shape) -> Shape:
    """``shape`` divided by ``2**scale_exponent(shape.V)`` (itself when that is 1).

    Examples
    --------
    >>> from gisif.synthetic import sphere
    >>> s = sphere(1).shape
    >>> unit_scaled(s) is s, bool(0.5 <= abs(unit_scaled(Shape(s.V * 1e-150, s.F)).V).max() < 1)
    (True, True)
    """
    exponent = scale_exponent(shape.V)
    if exponent == 0:
        return shape
    return Shape(np.ldexp(shape.V, -exponent), shape.F, shape.name, shape.normals, shape.source_ids)
