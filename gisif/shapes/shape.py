"""The ``Shape`` value: a triangle mesh (V, F) or a point cloud (P, F=None)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import InvalidShapeError, ParameterError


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
        raise ParameterError(f"name = {name!r} must be a string", arguments=("name",))
    if isinstance(shape, Shape):
        if F is not None:
            raise ParameterError("F was given with a Shape, which has its own faces; pass either a Shape or V and F",
                                 arguments=("F",))
        return shape if name in (None, shape.name) else Shape(shape.V, shape.F, name, shape.normals, shape.source_ids)
    if shape is None or isinstance(shape, (str, bytes)):
        raise ParameterError(f"shape = {shape!r} must be a Shape or an (n, 3) array of vertices (with F for a mesh); "
                             "read a file with gisif.read_shape", arguments=("shape",))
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
        raise ParameterError(f"{argument} = {value!r} is not a vertex id; pass an integer in 0..{n - 1}",
                             arguments=(argument,))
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


# -- validation ---------------------------------------------------------------------------------


@dataclass(frozen=True)
class Finding:
    """One problem found in a shape.

    Attributes
    ----------
    code : str
        Machine-readable kind, e.g. ``"non_manifold_edge"``.
    severity : {"error", "warning"}
        Errors stop the analysis; warnings are reported.
    count : int
        How many elements are affected.
    ids : tuple of int
        The first offending vertex or face ids.
    message : str
        What was found, where, and what to do.
    arguments : tuple of str
        The Python arguments the advice names (see ``GisifError.arguments``).
    """

    code: str
    severity: str
    count: int
    ids: tuple
    message: str
    arguments: tuple = ()


def _finding(code, severity, mask_or_ids, what, advice, name) -> Finding | None:
    ids = np.flatnonzero(mask_or_ids) if np.asarray(mask_or_ids).dtype == bool else np.asarray(mask_or_ids)
    if len(ids) == 0:
        return None
    first = ", ".join(str(int(i)) for i in ids[:5])
    return Finding(code, severity, int(len(ids)), tuple(int(i) for i in ids[:5]),
                   f"{name}: {len(ids)} {what} (first: {first}); {advice}")


REPAIR = "pass repair=True to gisif.prepare to fix it"


def directed_edges(F: np.ndarray) -> np.ndarray:
    """(3m, 2) the edges of every face in its orientation: all edges 0→1, then 1→2, then 2→0.

    Examples
    --------
    >>> directed_edges(np.array([[0, 1, 2]])).tolist()
    [[0, 1], [1, 2], [2, 0]]
    """
    return np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]])


def unique_rows(rows: np.ndarray, return_index: bool = False, return_counts: bool = False):
    """``np.unique(rows, axis=0, ...)`` for non-negative integer rows, through one int64 key per row where the
    key fits (5-10x faster than comparing rows).

    Examples
    --------
    >>> unique_rows(np.array([[1, 2], [0, 5], [1, 2]]), return_counts=True)[1].tolist()
    [1, 2]
    """
    rows = np.asarray(rows, dtype=np.int64)
    base = int(rows.max()) + 1 if rows.size else 1
    if rows.shape[1] * np.log2(base) >= 62:
        return np.unique(rows, axis=0, return_index=return_index, return_counts=return_counts)
    keys = np.zeros(len(rows), dtype=np.int64)
    for column in rows.T:
        keys = keys * base + column
    found = np.unique(keys, return_index=True, return_counts=return_counts)
    result = (rows[found[1]],) + ((found[1],) if return_index else ()) + ((found[2],) if return_counts else ())
    return result if len(result) > 1 else result[0]


def edge_face_counts(F: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unique undirected edges (sorted pairs) and how many faces use each."""
    return unique_rows(np.sort(directed_edges(F), axis=1), return_counts=True)


def euler_characteristic(shape: Shape) -> int:
    """``V − E + F`` of the mesh (2 − 2·genus for a closed connected surface).

    Examples
    --------
    >>> from gisif.synthetic import torus
    >>> euler_characteristic(torus(1).shape)
    0
    """
    edges, _ = edge_face_counts(shape.F)
    return int(shape.n_vertices - len(edges) + len(shape.F))


def vertex_components(shape: Shape) -> np.ndarray:
    """Connected-component label of each vertex (via faces; every point of a cloud is its own)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    n = shape.n_vertices
    if shape.F is None:
        return np.arange(n)
    rows, cols = directed_edges(shape.F).T
    graph = coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(n, n))
    return connected_components(graph, directed=False)[1]


def mesh_components(shape: Shape) -> list[np.ndarray]:
    """Vertex ids of each connected component of the referenced vertices, largest first."""
    labels = vertex_components(shape)
    referenced = np.zeros(shape.n_vertices, dtype=bool)
    referenced[shape.F.ravel()] = True
    groups = [np.flatnonzero((labels == c) & referenced) for c in np.unique(labels[referenced])]
    return sorted(groups, key=len, reverse=True)


#: Shapes whose largest coordinate lies outside ``[2^-SCALE_BAND, 2^SCALE_BAND]`` are analyzed scaled.
SCALE_BAND = 20


def scale_exponent(V: np.ndarray) -> int:
    """The power of two ``e`` that ``unit_scaled`` divides by: 0 for ordinary sizes, else that of the largest coordinate.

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


def validate(shape: Shape, k: int | None = None) -> list[Finding]:
    """Everything that is wrong with ``shape`` as input for the Laplace–Beltrami operator.

    Checks non-manifold edges and (pinch) vertices, degenerate and duplicate
    faces, duplicate and unreferenced vertices, inconsistent orientation,
    connected components, boundaries, and (with ``k``) too few vertices.

    Returns
    -------
    list of Finding
        Errors first; an empty list for a clean closed manifold.

    Examples
    --------
    >>> from gisif.synthetic import sphere
    >>> validate(sphere(1).shape)
    []
    """
    name = shape.name
    found = []
    if k is not None and shape.n_vertices <= k + 1:
        found.append(Finding("too_few_vertices", "error", shape.n_vertices, (),
                             f"{name}: {shape.n_vertices} vertices cannot give k = {k} eigenpairs; "
                             f"pass k <= {max(shape.n_vertices - 2, 1)}", ("k",)))
    rows = np.ascontiguousarray(shape.V + 0.0)  # one byte string per position (+0.0: −0.0 equals 0.0)
    _, first = np.unique(rows.view(np.dtype((np.void, rows.itemsize * rows.shape[1]))).ravel(), return_index=True)
    duplicate = np.ones(shape.n_vertices, dtype=bool)
    duplicate[first] = False
    advice = ("unwelded, they cut the surface open (repair=True welds them; a split pinch vertex stays doubled "
              "on purpose)" if shape.F is not None else "remove the duplicate points")
    found.append(_finding("duplicate_vertex", "warning" if shape.F is not None else "error", duplicate,
                          "vertices repeat the position of another vertex", advice, name))
    if shape.F is not None:
        found += _mesh_findings(shape)
    else:
        found.append(_flat_cloud(shape))
    found = [f for f in found if f is not None]
    return sorted(found, key=lambda f: f.severity != "error")


#: A point cloud whose second principal extent is below this fraction of its first lies on a line (to rounding).
COLLINEAR = 1e-9


def _flat_cloud(shape: Shape) -> Finding | None:
    """An error when the points lie on a line: they sample no surface, and no Laplace–Beltrami operator exists.

    Examples
    --------
    >>> line = Shape(np.column_stack([np.linspace(0, 1, 9), np.zeros(9), np.zeros(9)]), None, "line")
    >>> _flat_cloud(line).message
    'line: the 9 points lie on a line (second principal extent 0 of the first); a point cloud must sample a surface'
    """
    if shape.n_vertices < 3:
        return None
    extents = np.linalg.svd(shape.V - shape.V.mean(axis=0), compute_uv=False)
    ratio = float(extents[1] / extents[0]) if extents[0] > 0 else 0.0
    if ratio > COLLINEAR:
        return None
    return Finding("collinear_points", "error", shape.n_vertices, (),
                   f"{shape.name}: the {shape.n_vertices} points lie on a line (second principal extent {ratio:.2g} "
                   "of the first); a point cloud must sample a surface")


def _mesh_findings(shape: Shape) -> list[Finding | None]:
    shape = unit_scaled(shape)  # areas of a tiny shape would underflow
    V, F, name = shape.V, shape.F, shape.name
    found = []
    edges, counts = edge_face_counts(F)
    over = edges[counts > 2]
    if len(over):
        pairs = ", ".join(f"{a}-{b}" for a, b in over[:5])
        found.append(Finding("non_manifold_edge", "error", len(over), tuple(int(v) for v in over[:5, 0]),
                             f"{name}: {len(over)} non-manifold edges shared by more than two faces "
                             f"(first between vertices {pairs}); {REPAIR}"))
    repeated = (F[:, 0] == F[:, 1]) | (F[:, 1] == F[:, 2]) | (F[:, 2] == F[:, 0])
    area = 0.5 * np.linalg.norm(np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]]), axis=1)
    found.append(_finding("degenerate_face", "error", repeated | (area <= 1e-14 * shape.diameter**2),
                          "degenerate faces (zero area or a repeated corner)", REPAIR, name))
    _, first = unique_rows(np.sort(F, axis=1), return_index=True)
    duplicate = np.ones(len(F), dtype=bool)
    duplicate[first] = False
    found.append(_finding("duplicate_face", "error", duplicate, "faces repeat another face", REPAIR, name))
    referenced = np.zeros(shape.n_vertices, dtype=bool)
    referenced[F.ravel()] = True
    found.append(_finding("unreferenced_vertex", "error", ~referenced, "vertices belong to no face", REPAIR, name))
    if len(over) == 0 and not repeated.any():
        found.append(_finding("non_manifold_vertex", "error", _pinch_vertices(F, shape.n_vertices),
                              "non-manifold (pinch) vertices where separate sheets of faces touch", REPAIR, name))
        _, dcounts = unique_rows(directed_edges(F), return_counts=True)
        flipped = int((dcounts > 1).sum())
        if flipped:
            found.append(Finding("inconsistent_orientation", "warning", flipped, (),
                                 f"{name}: {flipped} edges are traversed in the same direction by both faces "
                                 "(inconsistent orientation); the Laplacian does not depend on it, but normals do"))
    boundary = edges[counts == 1]
    if len(boundary):
        on_boundary = np.unique(boundary)
        first = ", ".join(str(int(i)) for i in on_boundary[:5])
        found.append(Finding("boundary", "warning", len(boundary), tuple(int(i) for i in on_boundary[:5]),
                             f"{name}: {len(boundary)} boundary edges (first vertices: {first}); the method "
                             "assumes a closed surface and uses a Neumann condition here; close the holes if "
                             "the shape should be closed"))
    parts = mesh_components(shape) if referenced.any() else []
    if len(parts) > 1:
        sizes = ", ".join(str(len(p)) for p in parts[:5])
        found.append(Finding("components", "error", len(parts), tuple(int(p[0]) for p in parts[:5]),
                             f"{name}: {len(parts)} connected components (vertices: {sizes}{', …' if len(parts) > 5 else ''}); "
                             "each adds a zero eigenvalue; pass components='largest' or components='all' to gisif.prepare"))
    return found


def _pinch_vertices(F: np.ndarray, n: int) -> np.ndarray:
    """Vertices whose incident faces form more than one fan (assumes an edge-manifold mesh).

    Corners (a face at one of its vertices) are joined when their faces share an edge at
    that vertex; a vertex is a pinch when its corners fall into more than one component.

    Examples
    --------
    >>> bowtie = np.array([[0, 1, 2], [0, 3, 4]])  # two triangles touching at vertex 0
    >>> np.flatnonzero(_pinch_vertices(bowtie, 5)).tolist()
    [0]
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    corners = 3 * np.arange(len(F))[:, None]
    start, end = F.ravel(), F[:, [1, 2, 0]].ravel()  # half-edge j of a face runs from corner j to corner j + 1
    start_corner, end_corner = (corners + [0, 1, 2]).ravel(), (corners + [1, 2, 0]).ravel()
    keys = np.minimum(start, end).astype(np.int64) * n + np.maximum(start, end)
    order = np.argsort(keys, kind="stable")
    paired = np.flatnonzero(keys[order][1:] == keys[order][:-1])
    a, b = order[paired], order[paired + 1]
    same = start[a] == start[b]  # both faces run the edge the same way (inconsistent orientation)
    rows = np.concatenate([start_corner[a], end_corner[a]])
    cols = np.concatenate([np.where(same, start_corner[b], end_corner[b]), np.where(same, end_corner[b], start_corner[b])])
    graph = coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(3 * len(F), 3 * len(F)))
    labels = connected_components(graph, directed=False)[1]
    fans = unique_rows(np.column_stack([F.ravel(), labels]))[:, 0]
    return np.bincount(fans, minlength=n)[:n] > 1


def check_analyzable(shape: Shape, k: int | None = None) -> list[Finding]:
    """Raise ``InvalidShapeError`` listing every error in ``shape``; return the warnings.

    Examples
    --------
    >>> from gisif.synthetic import sphere
    >>> check_analyzable(sphere(1).shape, k=10)
    []
    """
    found = validate(shape, k)
    errors = [f for f in found if f.severity == "error"]
    if errors:
        raise InvalidShapeError("\n".join(f.message for f in errors), findings=errors,
                                arguments=tuple(a for f in errors for a in f.arguments))
    return found
