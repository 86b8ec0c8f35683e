"""Geodesic distances by the heat method (Crane et al. 2013), prefactored once per shape.

On a mesh the heat method runs on the *intrinsic Delaunay* triangulation of the surface (edge flips
that keep the surface and every vertex, Bobenko & Springborn 2007; Sharp & Crane 2020), whose cotangent
weights are all non-negative: on meshes with obtuse triangles (a fifth of the TOSCA edges have negative
cotangent weights) the plain cotangent heat method underestimates distances by 20%. Both operators are
factored once, so the distances from many sources come as a few sparse solves with many right-hand
sides (``from_vertices``). Non-manifold meshes and point clouds use potpourri3d's solvers.
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import scipy.sparse as sp

from ..linalg import positive_definite_solver

#: Sources solved together (memory: about ``6 × faces × BLOCK`` doubles for the gradients).
BLOCK = 128


def halfedge_twins(F: np.ndarray) -> np.ndarray | None:
    """``twin[3f + j]``: the halfedge opposite halfedge ``3f + j`` (from ``F[f, j]`` to ``F[f, (j + 1) % 3]``),
    −1 on the boundary; None where an edge has more than two faces or two faces orient it alike.

    Examples
    --------
    >>> halfedge_twins(np.array([[0, 1, 2], [2, 1, 3]])).tolist()
    [-1, 3, -1, 1, -1, -1]
    """
    tails, heads = F.ravel(), np.roll(F, -1, axis=1).ravel()
    index = {}
    for h, (u, v) in enumerate(zip(tails.tolist(), heads.tolist())):
        if (u, v) in index:
            return None
        index[(u, v)] = h
    return np.array([index.get((v, u), -1) for u, v in zip(tails.tolist(), heads.tolist())], dtype=np.int64)


def intrinsic_delaunay(F: np.ndarray, lengths: np.ndarray, twin: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Flip edges of the triangulation ``F`` (halfedge lengths ``lengths``, twins ``twin``) until every interior
    edge is Delaunay (its two opposite angles sum to at most π), keeping the surface's intrinsic metric.

    Returns the flipped faces and their halfedge lengths, (m, 3) each (``lengths[f, j]``: from corner j to j + 1).

    Examples
    --------
    >>> V = np.array([[0.0, 0, 0], [1, 0, 0], [0.5, 0.1, 0], [0.5, -0.1, 0]])  # a thin quad split the long way
    >>> F = np.array([[0, 1, 2], [1, 0, 3]])
    >>> H = np.linalg.norm(V[np.roll(F, -1, axis=1)] - V[F], axis=2)
    >>> flipped, _ = intrinsic_delaunay(F, H, halfedge_twins(F))
    >>> sorted(map(sorted, flipped.tolist()))  # now split the short way
    [[0, 2, 3], [1, 2, 3]]
    """
    F, L, twin = F.copy().tolist(), lengths.copy().tolist(), twin.tolist()
    stack = [h for h in range(len(twin)) if twin[h] > h]
    while stack:
        h = stack.pop()
        t = twin[h]
        if t < 0 or not _flip_needed(L, h, t):
            continue
        stack.extend(_flip(F, L, twin, h, t))
    return np.array(F, dtype=np.int64), np.array(L)


def _cot_opposite(L: list, h: int) -> float:
    """Cotangent of the angle opposite halfedge ``h`` in its face."""
    f, j = divmod(h, 3)
    a, b, c = L[f][j], L[f][(j + 1) % 3], L[f][(j + 2) % 3]
    area4 = np.sqrt(max((a + b + c) * (-a + b + c) * (a - b + c) * (a + b - c), 1e-300))
    return (b * b + c * c - a * a) / area4


def _flip_needed(L: list, h: int, t: int) -> bool:
    return _cot_opposite(L, h) + _cot_opposite(L, t) < -1e-12


def _flip(F: list, L: list, twin: list, h: int, t: int) -> list[int]:
    """Flip the edge of halfedges ``h`` (face u, v, a) and ``t`` (face v, u, b) to the edge a–b; the halfedges of
    the four outer edges, to be checked again."""
    f1, j1 = divmod(h, 3)
    f2, j2 = divmod(t, 3)
    u, v, a = F[f1][j1], F[f1][(j1 + 1) % 3], F[f1][(j1 + 2) % 3]
    b = F[f2][(j2 + 2) % 3]
    uv, va, au = L[f1][j1], L[f1][(j1 + 1) % 3], L[f1][(j1 + 2) % 3]
    ub, bv = L[f2][(j2 + 1) % 3], L[f2][(j2 + 2) % 3]
    outer = [twin[3 * f1 + (j1 + 1) % 3], twin[3 * f1 + (j1 + 2) % 3], twin[3 * f2 + (j2 + 1) % 3],
             twin[3 * f2 + (j2 + 2) % 3]]  # of v→a, a→u, u→b, b→v
    x_a = (uv * uv + au * au - va * va) / (2 * uv)
    x_b = (uv * uv + ub * ub - bv * bv) / (2 * uv)
    y_a, y_b = np.sqrt(max(au * au - x_a * x_a, 0.0)), -np.sqrt(max(ub * ub - x_b * x_b, 0.0))
    ab = float(np.hypot(x_a - x_b, y_a - y_b))
    F[f1], L[f1] = [u, b, a], [ub, ab, au]  # halfedges u→b, b→a, a→u
    F[f2], L[f2] = [v, a, b], [va, ab, bv]  # halfedges v→a, a→b, b→v
    new = [3 * f2, 3 * f1 + 2, 3 * f1, 3 * f2 + 2]  # v→a, a→u, u→b, b→v
    for g, o in zip(new, outer):
        twin[g] = o
        if o >= 0:
            twin[o] = g
    twin[3 * f1 + 1], twin[3 * f2 + 1] = 3 * f2 + 1, 3 * f1 + 1
    return [g for g, o in zip(new, outer) if o >= 0]


def face_layouts(L: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Each face laid out in the plane from its halfedge lengths (corner 0 at the origin, corner 1 on the x axis):
    (m, 3, 2) corner positions and (m,) areas."""
    l01, l12, l20 = L[:, 0], L[:, 1], L[:, 2]
    x = (l01**2 + l20**2 - l12**2) / (2 * l01)
    y = np.sqrt(np.maximum(l20**2 - x**2, 0.0))
    P = np.zeros((len(L), 3, 2))
    P[:, 1, 0] = l01
    P[:, 2, 0], P[:, 2, 1] = x, y
    return P, 0.5 * l01 * y


class MeshHeatDistances:
    """The heat method on the intrinsic Delaunay triangulation of a manifold mesh: ``u = (M + t L)⁻¹ δ``,
    ``X = −∇u / |∇u|``, ``L φ = −∇·X``, with ``L = Gᵀ A G`` the cotangent Laplacian of that triangulation
    (``G`` the per-face gradients, ``A`` the face areas), ``M`` its lumped mass and ``t`` its squared mean
    edge length.

    Examples
    --------
    >>> from gisif.synthetic import sphere
    >>> s = sphere(3).shape
    >>> d = MeshHeatDistances(s.V, s.F, halfedge_twins(s.F)).distances(np.array([0]))[0]
    >>> exact = np.arccos(np.clip(s.V @ s.V[0], -1, 1))  # great circles: the heat method is off by 2% on average
    >>> bool(np.abs(d - exact).mean() < 0.03)
    True
    """

    def __init__(self, V: np.ndarray, F: np.ndarray, twin: np.ndarray):
        lengths = np.linalg.norm(V[np.roll(F, -1, axis=1)] - V[F], axis=2)
        F, lengths = intrinsic_delaunay(F, lengths, twin)
        P, areas = face_layouts(lengths)
        n, m = len(V), len(F)
        rows = np.repeat(np.arange(m), 3)
        gradient = (P[:, [2, 0, 1]] - P[:, [1, 2, 0]]) @ np.array([[0.0, 1.0], [-1.0, 0.0]])  # edges opposite, turned
        gradient /= np.where(areas > 0, 2 * areas, np.inf)[:, None, None]  # ∇ of each corner's hat function
        self.G = [sp.csr_matrix((gradient[:, :, c].ravel(), (rows, F.ravel())), shape=(m, n)) for c in range(2)]
        self.D = [sp.csr_matrix(g.T @ sp.diags(areas)) for g in self.G]
        L = sp.csc_matrix(sum(d @ g for d, g in zip(self.D, self.G)))
        mass = np.maximum(np.bincount(F.ravel(), np.repeat(areas / 3, 3), minlength=n), 1e-300)
        self.n, self.m = n, m
        self.heat = positive_definite_solver(sp.diags(mass) + lengths.mean() ** 2 * L)
        self.poisson = positive_definite_solver(L + 1e-10 * L.diagonal().mean() / mass.mean() * sp.diags(mass))

    def distances(self, sources: np.ndarray) -> np.ndarray:
        """(len(sources), n) the distances from each source (one block of solves)."""
        b = len(sources)
        delta = np.zeros((self.n, b))
        delta[sources, np.arange(b)] = 1.0
        u = self.heat(delta)
        gx, gy = (g @ u for g in self.G)
        norm = np.sqrt(gx**2 + gy**2)
        norm[norm == 0] = np.inf
        phi = -self.poisson(self.D[0] @ (gx / norm) + self.D[1] @ (gy / norm))  # X = −∇u / |∇u|
        return np.maximum(phi - phi[sources, np.arange(b)], 0.0).T


class GeodesicDistances:
    """Single- and multi-source geodesic distances on a mesh or a point cloud.

    Examples
    --------
    >>> from gisif.synthetic import sphere
    >>> g = GeodesicDistances(sphere(3).shape)
    >>> round(float(g.from_vertex(0).max()), 1)  # half a great circle
    3.1
    >>> both = np.vstack(list(g.from_vertices([0, 5])))
    >>> bool(np.allclose(both, np.vstack([g.from_vertex(0), g.from_vertex(5)])))
    True
    """

    def __init__(self, shape):
        import potpourri3d as pp3d

        twin = None if shape.F is None else halfedge_twins(shape.F)
        self._mesh = None if twin is None else MeshHeatDistances(shape.V, shape.F, twin)
        if self._mesh is None:
            self._solver = (pp3d.PointCloudHeatSolver(shape.V) if shape.F is None
                            else pp3d.MeshHeatMethodDistanceSolver(shape.V, shape.F))

    def from_vertex(self, i: int) -> np.ndarray:
        """(n,) geodesic distance from vertex ``i`` (the heat method's tiny negative values clipped to 0)."""
        if self._mesh is not None:
            return self._mesh.distances(np.array([int(i)]))[0]
        return np.maximum(np.asarray(self._solver.compute_distance(int(i))), 0.0)

    def from_vertices(self, ids) -> Iterator[np.ndarray]:
        """The distances from each of ``ids`` in turn, (n,) arrays; on a mesh ``BLOCK`` sources solved at a time."""
        ids = np.asarray(ids, dtype=np.int64)
        if self._mesh is None:
            yield from (self.from_vertex(i) for i in ids)
            return
        for lo in range(0, len(ids), BLOCK):
            yield from self._mesh.distances(ids[lo:lo + BLOCK])

    def from_set(self, ids) -> np.ndarray:
        """(n,) geodesic distance to the nearest of the vertices ``ids`` (clipped at 0)."""
        if self._mesh is not None:
            return np.min(np.vstack(list(self.from_vertices(ids))), axis=0)
        return np.maximum(np.asarray(self._solver.compute_distance_multisource([int(i) for i in ids])), 0.0)
