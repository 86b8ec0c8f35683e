"""Validation: everything that is wrong with a shape as input for the Laplace–Beltrami operator."""

from __future__ import annotations

import hashlib
from dataclasses import dataclass

import numpy as np

from ..checks import instance, integer
from ..errors import InvalidShapeError, Text, named, python_only
from .shape import Shape, unit_scaled
from .topology import HalfEdges, half_edges, mesh_components, unique_rows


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
    message : Text
        What was found, where, and what to do (a ``str``; ``gisif.errors.Text``).
    arguments : tuple of str
        The Python arguments the advice names (see ``GisifError.arguments``).
    """

    code: str
    severity: str
    count: int
    ids: tuple
    message: str
    arguments: tuple = ()

    def __post_init__(self):
        object.__setattr__(self, "message", Text(self.message))


def _finding(code, severity, mask_or_ids, what, advice, name) -> Finding | None:
    ids = np.flatnonzero(mask_or_ids) if np.asarray(mask_or_ids).dtype == bool else np.asarray(mask_or_ids)
    if len(ids) == 0:
        return None
    first = ", ".join(str(int(i)) for i in ids[:5])
    return Finding(code, severity, int(len(ids)), tuple(int(i) for i in ids[:5]),
                   Text(f"{name}: {len(ids)} {what} (first: {first}); {advice}"), Text(advice).arguments)


REPAIR = f"pass {named('repair', True)}{python_only(' to gisif.prepare')} to fix it"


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
    instance(shape, Shape, "shape", "a gisif Shape (gisif.read_shape, or gisif.Shape(V, F))")
    k = None if k is None else integer(k, "k", low=1)
    name = shape.name
    found = []
    if k is not None and shape.n_vertices <= k + 1:
        found.append(Finding("too_few_vertices", "error", shape.n_vertices, (),
                             Text(f"{name}: {shape.n_vertices} vertices cannot give {named('k')} = {k} eigenpairs; "
                                  f"pass {named('k')} <= {max(shape.n_vertices - 2, 1)}"), ("k",)))
    found += _shape_findings(shape)
    return sorted(found, key=lambda f: f.severity != "error")


def _shape_findings(shape: Shape) -> tuple[Finding, ...]:
    """What ``validate`` finds apart from ``k``, remembered on the shape beside a hash of its arrays: a shape
    validated again (``prepare``, then ``analyze``) costs a hash (3 ms at 80k vertices instead of 150 ms), and one
    whose arrays were changed meanwhile (through a view that stayed writable) is validated afresh.

    Examples
    --------
    >>> from gisif.synthetic import sphere
    >>> s = sphere(1).shape
    >>> _shape_findings(s) is _shape_findings(s)
    True
    """
    digest = hashlib.sha256(f"{shape.V.shape} {None if shape.F is None else shape.F.shape}".encode())
    for array in (shape.V, shape.F):
        if array is not None:
            digest.update(np.ascontiguousarray(array))
    remembered = getattr(shape, "_validated", None)
    if remembered is not None and remembered[0] == digest.digest():
        return remembered[1]
    found = tuple(f for f in _findings(shape) if f is not None)
    object.__setattr__(shape, "_validated", (digest.digest(), found))  # a memo of its content, not a field
    return found


def _findings(shape: Shape) -> list[Finding | None]:
    name = shape.name
    rows = np.ascontiguousarray(shape.V + 0.0)  # one byte string per position (+0.0: −0.0 equals 0.0)
    _, first = np.unique(rows.view(np.dtype((np.void, rows.itemsize * rows.shape[1]))).ravel(), return_index=True)
    duplicate = np.ones(shape.n_vertices, dtype=bool)
    duplicate[first] = False
    advice = (f"unwelded, they cut the surface open ({named('repair', True)} welds them; a split pinch vertex stays "
              "doubled on purpose)" if shape.F is not None else "remove the duplicate points")
    found = [_finding("duplicate_vertex", "warning" if shape.F is not None else "error", duplicate,
                      "vertices repeat the position of another vertex", advice, name)]
    return found + (_mesh_findings(shape) if shape.F is not None else [_flat_cloud(shape)])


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
    he = half_edges(F)
    edges, counts = he.edges, he.counts
    over = edges[counts > 2]
    if len(over):
        pairs = ", ".join(f"{a}-{b}" for a, b in over[:5])
        found.append(Finding("non_manifold_edge", "error", len(over), tuple(int(v) for v in over[:5, 0]),
                             f"{name}: {len(over)} non-manifold edges shared by more than two faces "
                             f"(first between vertices {pairs}); {REPAIR}", ("repair",)))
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
        found.append(_finding("non_manifold_vertex", "error", _pinch_vertices(he, shape.n_vertices),
                              "non-manifold (pinch) vertices where separate sheets of faces touch", REPAIR, name))
        flipped = int((he.start[he.first] == he.start[he.second]).sum())  # one pair per interior edge here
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
                             Text(f"{name}: {len(parts)} connected components (vertices: {sizes}"
                                  f"{', …' if len(parts) > 5 else ''}); each adds a zero eigenvalue; pass "
                                  f"{named('components', 'largest')} or {named('components', 'all')}"
                                  f"{python_only(' to gisif.prepare')}"), ("components",)))
    return found


def _pinch_vertices(he: HalfEdges, n: int) -> np.ndarray:
    """Vertices whose incident faces form more than one fan (assumes an edge-manifold mesh).

    Corners (a face at one of its vertices) are joined when their faces share an edge at
    that vertex; a vertex is a pinch when its corners fall into more than one component.

    Examples
    --------
    >>> bowtie = np.array([[0, 1, 2], [0, 3, 4]])  # two triangles touching at vertex 0
    >>> np.flatnonzero(_pinch_vertices(half_edges(bowtie), 5)).tolist()
    [0]
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    corners = len(he.start)  # half-edge h starts at corner h and ends at the next corner of its face
    end_corner = np.arange(corners) + np.tile([1, 1, -2], corners // 3)
    a, b = he.first, he.second
    same = he.start[a] == he.start[b]  # both faces run the edge the same way (inconsistent orientation)
    rows = np.concatenate([a, end_corner[a]])
    cols = np.concatenate([np.where(same, b, end_corner[b]), np.where(same, end_corner[b], b)])
    graph = coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(corners, corners))
    labels = connected_components(graph, directed=False)[1]
    fans = unique_rows(np.column_stack([he.start, labels]))[:, 0]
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
        raise InvalidShapeError(Text("\n").join(f.message for f in errors), findings=errors)
    return found
