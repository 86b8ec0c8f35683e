"""Mesh connectivity: directed and undirected edges, components, the Euler characteristic."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .shape import Shape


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
    key fits (faster than comparing rows: docs/experiments/implementation_choices.md).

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


class HalfEdges(NamedTuple):
    """The half-edges of a mesh (face ``f``'s ``j``-th runs from corner ``3f + j`` to corner ``3f + (j + 1) % 3``),
    sorted once by undirected edge: the edges, how many faces use each, and the half-edges that share one."""

    #: (3m,) the first and last vertex of each half-edge, face by face (``F.ravel()`` order).
    start: np.ndarray
    end: np.ndarray
    #: (E, 2) the undirected edges as sorted pairs, in lexicographic order, and (E,) the faces using each.
    edges: np.ndarray
    counts: np.ndarray
    #: Half-edges ``first[i]`` and ``second[i]`` run along the same undirected edge (consecutive in the sort: an
    #: edge of c faces gives c - 1 such pairs).
    first: np.ndarray
    second: np.ndarray


def half_edges(F: np.ndarray) -> HalfEdges:
    """The half-edges of the triangles ``F``, sorted by undirected edge once (``HalfEdges``).

    Examples
    --------
    >>> he = half_edges(np.array([[0, 1, 2], [0, 2, 3]]))  # two triangles sharing the edge 0-2
    >>> he.edges.tolist(), he.counts.tolist()
    ([[0, 1], [0, 2], [0, 3], [1, 2], [2, 3]], [1, 2, 1, 1, 1])
    >>> he.first.tolist(), he.second.tolist()  # half-edge 2 runs 2 -> 0, half-edge 3 runs 0 -> 2
    ([2], [3])
    """
    start, end = F.ravel().astype(np.int64), F[:, [1, 2, 0]].ravel().astype(np.int64)
    low, high = np.minimum(start, end), np.maximum(start, end)
    order = np.argsort(low * (int(high.max(initial=0)) + 1) + high, kind="stable")
    low, high = low[order], high[order]
    new = np.ones(len(order), dtype=bool)
    new[1:] = (low[1:] != low[:-1]) | (high[1:] != high[:-1])
    heads = np.flatnonzero(new)
    paired = np.flatnonzero(~new[1:])
    return HalfEdges(start, end, np.column_stack([low[heads], high[heads]]), np.diff(heads, append=len(order)),
                     order[paired], order[paired + 1])


def edge_face_counts(F: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unique undirected edges (sorted pairs, in lexicographic order) and how many faces use each.

    Examples
    --------
    >>> edges, counts = edge_face_counts(np.array([[0, 1, 2], [0, 2, 3]]))
    >>> edges[counts == 2].tolist()
    [[0, 2]]
    """
    he = half_edges(F)
    return he.edges, he.counts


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
