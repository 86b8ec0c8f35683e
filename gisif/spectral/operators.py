"""Laplace–Beltrami operators as a symmetric pair (stiffness L, lumped mass S).

``L`` is positive semidefinite (libigl's ``cotmatrix`` is negative
semidefinite and is negated here, once). ``S`` is a diagonal mass matrix.
The generalized eigenproblem is ``L φ = λ S φ``.
"""

from __future__ import annotations

from collections.abc import Callable

import igl
import numpy as np
import scipy.sparse as sp

from ..checks import choice
from ..errors import InvalidShapeError, ParameterError, named
from ..shapes.shape import Shape, as_shape

MASS_TYPES = {"voronoi": igl.MASSMATRIX_TYPE_VORONOI, "barycentric": igl.MASSMATRIX_TYPE_BARYCENTRIC}


def cotangent_stiffness(V: np.ndarray, F: np.ndarray) -> sp.csc_matrix:
    """Cotangent stiffness matrix, positive semidefinite.

    Parameters
    ----------
    V : (n, 3) float array
    F : (m, 3) int array

    Returns
    -------
    scipy.sparse.csc_matrix
        ``L`` with ``L @ 1 = 0`` and ``x @ L @ x >= 0``.

    Examples
    --------
    >>> from gisif.synthetic import sphere
    >>> s = sphere(1).shape
    >>> L = cotangent_stiffness(s.V, s.F)
    >>> bool(abs(L @ np.ones(s.n_vertices)).max() < 1e-12)
    True
    """
    return sp.csc_matrix(-igl.cotmatrix(V, F))


def lumped_mass(V: np.ndarray, F: np.ndarray, kind: str = "voronoi") -> np.ndarray:
    """Diagonal of the lumped mass matrix: mixed Voronoi areas (default) or barycentric thirds.

    Returns
    -------
    (n,) float array
        Per-vertex areas; they sum to the surface area.

    Examples
    --------
    >>> from gisif.synthetic import sphere
    >>> s = sphere(3).shape
    >>> round(float(lumped_mass(s.V, s.F).sum()), 2)  # close to 4 pi
    12.51
    """
    if kind not in MASS_TYPES:
        raise ParameterError(f"{named('mass')} = {kind!r} is not one of {', '.join(MASS_TYPES)}")
    return np.asarray(igl.massmatrix(V, F, MASS_TYPES[kind]).diagonal(), dtype=np.float64)




def default_operator(shape: Shape) -> str:
    """``"pbmh"`` for a point cloud, ``"cotangent"`` for a mesh."""
    return "pbmh" if shape.is_point_cloud else "cotangent"


def laplace_beltrami(shape, F=None, *, mass: str = "voronoi",
                     operator: str | None = None) -> tuple[sp.csc_matrix, np.ndarray]:
    """The pair ``(L, s)``: stiffness and the diagonal of the lumped mass matrix, ``L φ = λ diag(s) φ``.

    Parameters
    ----------
    shape, F : Shape, or (n, 3) vertex positions and optionally (m, 3) triangles (none: a point cloud)
    mass : {"voronoi", "barycentric"}
        Lumped mass of the cotangent operator.
    operator : {"cotangent", "pbmh", "tufted"}, optional
        Cotangent Laplacian (meshes), point-based manifold harmonics (Liu et al. 2012),
        or the robust tufted Laplacian (Sharp & Crane 2020; meshes and clouds). By
        default cotangent for a mesh and pbmh for a point cloud.

    Returns
    -------
    L : (n, n) scipy.sparse.csc_matrix
        Positive semidefinite stiffness.
    s : (n,) float array
        The lumped mass; ``stiffness_and_mass`` gives it as a sparse matrix ``M`` instead.

    Examples
    --------
    >>> from gisif.synthetic import sphere
    >>> c = sphere(2).shape
    >>> L, s = laplace_beltrami(c.V, c.F)
    >>> L.shape, s.shape
    ((162, 162), (162,))
    """
    shape = as_shape(shape, F)
    operator = default_operator(shape) if operator is None else choice(operator, tuple(BUILDERS), "operator")
    mass = choice(mass, tuple(MASS_TYPES), "mass")
    return BUILDERS[operator](shape, mass)


def _cotangent(shape: Shape, mass: str) -> tuple[sp.csc_matrix, np.ndarray]:
    if shape.is_point_cloud:
        raise ParameterError(f"{shape.name}: a point cloud has no faces; pass {named('operator', 'pbmh')} or "
                             f"{named('operator', 'tufted')}")
    return cotangent_stiffness(shape.V, shape.F), lumped_mass(shape.V, shape.F, mass)


def _pbmh(shape: Shape, mass: str) -> tuple[sp.csc_matrix, np.ndarray]:
    return point_cloud_laplacian(shape.V, name=shape.name)


def _tufted(shape: Shape, mass: str) -> tuple[sp.csc_matrix, np.ndarray]:
    if shape.is_point_cloud:
        return tufted_laplacian(shape.V)
    import robust_laplacian

    L, M = robust_laplacian.mesh_laplacian(shape.V, shape.F)
    return sp.csc_matrix(L), np.asarray(M.diagonal(), dtype=np.float64)


#: How each operator of ``gisif.analysis.params.OPERATORS`` is built: a new one is a function here and its line
#: there. ``None`` picks ``default_operator``.
BUILDERS: dict[str, Callable[[Shape, str], tuple[sp.csc_matrix, np.ndarray]]] = {
    "cotangent": _cotangent,
    "pbmh": _pbmh,
    "tufted": _tufted,
}


def stiffness_and_mass(shape, F=None, *, mass: str = "voronoi",
                       operator: str | None = None) -> tuple[sp.csc_matrix, sp.csc_matrix]:
    """The pair ``(L, M)`` of sparse matrices, ``L φ = λ M φ``, as robust_laplacian and pyFM give it.

    The same operator as ``laplace_beltrami`` (same arguments), with the lumped mass as a
    diagonal sparse matrix ``M`` (CSC, like ``L``) rather than the vector of its diagonal.

    Examples
    --------
    >>> from gisif.synthetic import sphere
    >>> c = sphere(2).shape
    >>> L, M = stiffness_and_mass(c.V, c.F)
    >>> M.shape, bool((M.diagonal() == laplace_beltrami(c.V, c.F)[1]).all())
    ((162, 162), True)
    """
    L, s = laplace_beltrami(shape, F, mass=mass, operator=operator)
    return L, sp.diags(s, format="csc")


# -- point clouds --------------------------------------------------------------------------------

#: Neighbours used for tangent planes and local Voronoi cells.
TANGENT_NEIGHBOURS = 12
#: Default heat-kernel width ``t = KERNEL_SCALE · h²`` with ``h² = area / n`` the mean point spacing squared.
KERNEL_SCALE = 1.0


def tangent_frames(P: np.ndarray, neighbours: np.ndarray) -> np.ndarray:
    """(n, 3, 3) frames from PCA of each point's neighbours: rows are two tangent directions and the normal."""
    local = P[neighbours] - P[neighbours].mean(axis=1, keepdims=True)
    _, vectors = np.linalg.eigh(np.einsum("nki,nkj->nij", local, local))
    return np.transpose(vectors[:, :, ::-1], (0, 2, 1))  # largest variance first, normal last


def _clip_polygons(poly: np.ndarray, count: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Clip convex polygons by the half-planes ``x·q ≤ |q|²/2`` (one per polygon), vectorized."""
    n, cap, _ = poly.shape
    idx = np.arange(cap)
    valid = idx[None, :] < count[:, None]
    nxt = np.where(idx[None, :] + 1 < count[:, None], idx[None, :] + 1, 0)
    a = poly
    b = np.take_along_axis(poly, nxt[:, :, None], axis=1)
    limit = 0.5 * (q**2).sum(axis=1)[:, None]
    da = (a * q[:, None, :]).sum(axis=2) - limit
    db = (b * q[:, None, :]).sum(axis=2) - limit
    inside_a, inside_b = da <= 0, db <= 0
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(da != db, da / (da - db), 0.0)
    cross = a + s[:, :, None] * (b - a)
    slots = np.stack([a, cross], axis=2).reshape(n, 2 * cap, 2)
    keep = np.stack([valid & inside_a, valid & (inside_a != inside_b)], axis=2).reshape(n, 2 * cap)
    order = np.argsort(~keep, axis=1, kind="stable")[:, :cap]
    return np.take_along_axis(slots, order[:, :, None], axis=1), np.minimum(keep.sum(axis=1), cap)


def _voronoi_cells(P: np.ndarray, tree, ids: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray]:
    """Areas of the tangent-plane Voronoi cells of points ``ids`` among their ``k`` nearest neighbours,
    and whether each cell is closed by them (does not touch the initial bounding square)."""
    distance, neighbours = tree.query(P[ids], k + 1)
    frames = tangent_frames(P, neighbours[:, : TANGENT_NEIGHBOURS + 1])
    offsets = P[neighbours[:, 1:]] - P[ids][:, None, :]
    planar = np.einsum("nkj,nij->nki", offsets, frames[:, :2, :])  # (n, k, 2) tangent coordinates
    reach = 2.0 * distance[:, -1:]
    square = np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]])
    poly = np.zeros((len(ids), k + 5, 2))
    poly[:, :4] = square[None] * reach[:, :, None]
    count = np.full(len(ids), 4)
    for j in range(k):
        poly, count = _clip_polygons(poly, count, planar[:, j])
    idx = np.arange(poly.shape[1])
    valid = idx[None, :] < count[:, None]
    nxt = np.where(idx[None, :] + 1 < count[:, None], idx[None, :] + 1, 0)
    x, y = poly[..., 0], poly[..., 1]
    cross = x * np.take_along_axis(y, nxt, 1) - np.take_along_axis(x, nxt, 1) * y
    closed = ~(valid & (np.abs(poly).max(axis=2) >= reach * (1 - 1e-12))).any(axis=1)
    return 0.5 * np.abs(np.where(valid, cross, 0.0).sum(axis=1)), closed


def local_voronoi_areas(P: np.ndarray, k: int = 16) -> np.ndarray:
    """Area of each point's Voronoi cell on its PCA tangent plane (Liu et al. 2012).

    Cells are clipped by the bisectors of the ``k`` nearest neighbours; a cell that
    those do not close is recomputed with ``4k`` neighbours.

    Examples
    --------
    >>> g = np.stack(np.meshgrid(np.arange(9.0), np.arange(9.0)), -1).reshape(-1, 2)
    >>> P = np.column_stack([g, np.zeros(len(g))])
    >>> round(float(local_voronoi_areas(P)[40]), 12)  # a unit grid: unit cells
    1.0
    """
    from scipy.spatial import cKDTree

    tree = cKDTree(P)
    k = min(k, len(P) - 1)
    areas, closed = _voronoi_cells(P, tree, np.arange(len(P)), k)
    open_ids = np.flatnonzero(~closed)
    if len(open_ids) and k < len(P) - 1:
        areas[open_ids], _ = _voronoi_cells(P, tree, open_ids, min(4 * k, len(P) - 1))
    return areas


def point_cloud_laplacian(P: np.ndarray, kernel_width: float | None = None,
                          name: str = "points") -> tuple[sp.csc_matrix, np.ndarray]:
    """Point-based manifold harmonics operator (Liu, Prabhakaran & Guo 2012) as a symmetric pair.

    With ``D = diag(A)`` the local Voronoi areas on estimated tangent planes and
    ``G_ij = exp(−‖p_i − p_j‖²/4t) / (4πt²)`` the heat-kernel weights, the
    operator ``(Δf)_i = Σ_j G_ij A_j (f_i − f_j)`` (that is ``L = G·D`` up to the
    diagonal) becomes the generalized problem ``K φ = λ D φ`` with the symmetric
    positive semidefinite ``K = D (diag(G A) − G) D``.

    Parameters
    ----------
    P : (n, 3) points
    kernel_width : float, optional
        ``t``; by default ``KERNEL_SCALE · h²`` with ``h² = Σ A / n`` from the sampling density.

    Returns
    -------
    K : (n, n) sparse stiffness, mass : (n,) Voronoi areas

    Examples
    --------
    >>> from gisif.synthetic import sphere
    >>> K, a = point_cloud_laplacian(sphere(3).shape.V)
    >>> round(float(a.sum()), 1)  # about 4π
    12.5
    """
    from scipy.spatial import cKDTree

    areas = local_voronoi_areas(P)
    t = KERNEL_SCALE * areas.sum() / len(P) if kernel_width is None else float(kernel_width)
    if not t > 0:
        raise ParameterError(f"kernel width must be positive, got {t}")
    pairs = cKDTree(P).sparse_distance_matrix(cKDTree(P), max_distance=6.0 * np.sqrt(t), output_type="coo_matrix")
    off = pairs.row != pairs.col
    rows, cols, dist = pairs.row[off], pairs.col[off], pairs.data[off]
    weights = np.exp(-dist**2 / (4 * t)) / (4 * np.pi * t**2) * areas[rows] * areas[cols]
    W = sp.csc_matrix((weights, (rows, cols)), shape=(len(P), len(P)))
    W = (W + W.T) / 2
    _raise_for_isolated_points(W, name)
    K = sp.diags(np.asarray(W.sum(axis=1)).ravel()) - W
    return sp.csc_matrix(K), areas


def _raise_for_isolated_points(W: sp.spmatrix, name: str) -> None:
    """A point farther than the kernel's reach from the rest would add a zero eigenvalue: refuse it."""
    from scipy.sparse.csgraph import connected_components

    count, labels = connected_components(W, directed=False)
    if count > 1:
        main = np.bincount(labels).argmax()
        stray = np.flatnonzero(labels != main)
        raise InvalidShapeError(
            f"{name}: {len(stray)} points are cut off from the rest of the cloud by more than the kernel's "
            f"reach (outliers? first ids: {', '.join(map(str, stray[:5]))}); remove them or pass a larger "
            "kernel width", findings=[])


def tufted_laplacian(P: np.ndarray) -> tuple[sp.csc_matrix, np.ndarray]:
    """The robust point-cloud ("tufted") Laplacian of Sharp & Crane 2020, via robust-laplacian.

    Examples
    --------
    >>> from gisif.synthetic import sphere
    >>> L, a = tufted_laplacian(sphere(2).shape.V)
    >>> L.shape
    (162, 162)
    """
    import robust_laplacian

    L, M = robust_laplacian.point_cloud_laplacian(np.asarray(P, dtype=np.float64))
    return sp.csc_matrix(L), np.asarray(M.diagonal(), dtype=np.float64)
