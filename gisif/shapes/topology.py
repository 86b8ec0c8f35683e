"""Mesh connectivity: directed and undirected edges, components, the Euler characteristic."""

from __future__ import annotations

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
