"""Tessellations that keep the symmetries of the surfaces built on them."""

from __future__ import annotations

import numpy as np

from ..shapes.topology import directed_edges


def icosahedron() -> tuple[np.ndarray, np.ndarray]:
    """Regular icosahedron on the unit sphere, outward-oriented."""
    t = (1 + np.sqrt(5)) / 2
    V = np.array([[-1, t, 0], [1, t, 0], [-1, -t, 0], [1, -t, 0], [0, -1, t], [0, 1, t],
                  [0, -1, -t], [0, 1, -t], [t, 0, -1], [t, 0, 1], [-t, 0, -1], [-t, 0, 1]], dtype=float)
    F = np.array([[0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11], [1, 5, 9], [5, 11, 4],
                  [11, 10, 2], [10, 7, 6], [7, 1, 8], [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8],
                  [3, 8, 9], [4, 9, 5], [2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1]], dtype=np.int64)
    return V / np.linalg.norm(V, axis=1, keepdims=True), F


def subdivide_on_sphere(V: np.ndarray, F: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """One 1-to-4 midpoint subdivision, new vertices projected onto the unit sphere."""
    edges = np.sort(directed_edges(F), axis=1)
    unique, inverse = np.unique(edges, axis=0, return_inverse=True)
    mid = V[unique].mean(axis=1)
    mid /= np.linalg.norm(mid, axis=1, keepdims=True)
    m = len(F)
    e = len(V) + inverse.reshape(3, m).T  # ids of the midpoints of edges 01, 12, 20
    a, b, c = F.T
    F2 = np.concatenate([np.column_stack([a, e[:, 0], e[:, 2]]), np.column_stack([b, e[:, 1], e[:, 0]]),
                         np.column_stack([c, e[:, 2], e[:, 1]]), e])
    return np.vstack([V, mid]), F2


def icosphere(level: int) -> tuple[np.ndarray, np.ndarray]:
    """Unit icosphere with ``10·4^level + 2`` vertices; keeps the icosahedral group I_h exactly."""
    V, F = icosahedron()
    for _ in range(level):
        V, F = subdivide_on_sphere(V, F)
    return V, F


def uv_grid(n_theta: int, n_phi: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A latitude–longitude tessellation of the sphere's parameter domain.

    Vertices: the two poles, ``n_phi − 1`` rings of ``n_theta`` vertices at
    ``θ_j = 2πj/n_theta``, and one vertex at the centre of each quad, so each
    quad becomes four triangles and the tessellation has every symmetry of the
    grid (rotations by ``2π/n_theta``, mirrors ``θ → −θ`` and ``φ → π − φ``).

    Returns
    -------
    theta, phi : (n,) parameters of the vertices (φ = 0 at the north pole)
    F : (m, 3) triangles, outward-oriented for a sphere
    """
    rings_phi = np.pi * np.arange(1, n_phi) / n_phi
    ring_theta = 2 * np.pi * np.arange(n_theta) / n_theta
    theta = [np.zeros(1), np.tile(ring_theta, n_phi - 1), np.zeros(1)]
    phi = [np.zeros(1), np.repeat(rings_phi, n_theta), np.full(1, np.pi)]
    north, south = 0, 1 + (n_phi - 1) * n_theta
    ring = lambda i, j: 1 + i * n_theta + (j % n_theta)  # noqa: E731 -- vertex j of ring i
    centre_base = south + 1
    faces = []
    j = np.arange(n_theta)
    faces.append(np.column_stack([np.full(n_theta, north), ring(0, j), ring(0, j + 1)]))
    faces.append(np.column_stack([np.full(n_theta, south), ring(n_phi - 2, j + 1), ring(n_phi - 2, j)]))
    centre_theta, centre_phi = [], []
    for i in range(n_phi - 2):
        c = centre_base + i * n_theta + j
        a, b, d, e = ring(i, j), ring(i, j + 1), ring(i + 1, j + 1), ring(i + 1, j)
        faces += [np.column_stack([c, b, a]), np.column_stack([c, d, b]),
                  np.column_stack([c, e, d]), np.column_stack([c, a, e])]
        centre_theta.append(ring_theta + np.pi / n_theta)
        centre_phi.append(np.full(n_theta, (rings_phi[i] + rings_phi[i + 1]) / 2))
    theta = np.concatenate(theta + centre_theta)
    phi = np.concatenate(phi + centre_phi)
    return theta, phi, np.concatenate(faces).astype(np.int64)


def torus_grid(n_u: int, n_v: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A doubly periodic tessellation of the torus's parameter domain [0, 2π)².

    Each grid quad gets a centre vertex and four triangles, so the tessellation
    keeps the translations by ``2π/n_u`` and ``2π/n_v`` and the mirrors ``u → −u``,
    ``v → −v``.

    Returns
    -------
    u, v : (n,) parameters of the vertices
    F : (m, 3) triangles
    """
    iu, iv = np.meshgrid(np.arange(n_u), np.arange(n_v), indexing="ij")
    corner = lambda i, j: (i % n_u) * n_v + (j % n_v)  # noqa: E731
    a, b = corner(iu, iv).ravel(), corner(iu + 1, iv).ravel()
    c, d = corner(iu + 1, iv + 1).ravel(), corner(iu, iv + 1).ravel()
    centre = n_u * n_v + np.arange(n_u * n_v)
    F = np.concatenate([np.column_stack([centre, a, b]), np.column_stack([centre, b, c]),
                        np.column_stack([centre, c, d]), np.column_stack([centre, d, a])])
    u = np.concatenate([2 * np.pi * iu.ravel() / n_u, 2 * np.pi * (iu.ravel() + 0.5) / n_u])
    v = np.concatenate([2 * np.pi * iv.ravel() / n_v, 2 * np.pi * (iv.ravel() + 0.5) / n_v])
    return u, v, F.astype(np.int64)


def polar_domain(radii: np.ndarray, n_sectors: int, keep) -> tuple[np.ndarray, np.ndarray]:
    """A planar region made of cells of a polar grid, triangulated with the grid's symmetries.

    Parameters
    ----------
    radii : (R + 1,) increasing radii, ``radii[0] == 0``
    n_sectors : number of angular sectors; sector ``j`` spans ``[2πj/S, 2π(j+1)/S]``
    keep : callable ``keep(ring, sector) -> bool`` arrays; which cells belong to the region
        (ring 0 is the central fan and must be kept or dropped as a whole)

    Returns
    -------
    P : (p, 2) points, F : (t, 3) counter-clockwise triangles
    """
    rings = len(radii) - 1
    ring_of, sector_of = np.meshgrid(np.arange(rings), np.arange(n_sectors), indexing="ij")
    mask = np.asarray(keep(ring_of, sector_of), dtype=bool)
    angle = 2 * np.pi * np.arange(n_sectors) / n_sectors
    corners = [np.zeros((1, 2))] + [np.column_stack([r * np.cos(angle), r * np.sin(angle)]) for r in radii[1:]]
    corner = lambda i, j: 0 if i == 0 else 1 + (i - 1) * n_sectors + (j % n_sectors)  # noqa: E731
    points = list(corners)
    next_id = 1 + rings * n_sectors
    faces = []
    for i, j in zip(*np.nonzero(mask)):
        if i == 0:
            faces.append([0, corner(1, j), corner(1, j + 1)])
            continue
        mid_r, mid_a = (radii[i] + radii[i + 1]) / 2, 2 * np.pi * (j + 0.5) / n_sectors
        points.append([[mid_r * np.cos(mid_a), mid_r * np.sin(mid_a)]])
        c = next_id
        next_id += 1
        a, b, d, e = corner(i, j), corner(i, j + 1), corner(i + 1, j + 1), corner(i + 1, j)
        faces += [[c, a, e], [c, e, d], [c, d, b], [c, b, a]]
    return compact(np.vstack(points), np.array(faces, dtype=np.int64))


def compact(V: np.ndarray, F: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Drop vertices no face uses, keeping the order of the rest."""
    used = np.zeros(len(V), dtype=bool)
    used[F.ravel()] = True
    new_id = np.cumsum(used) - 1
    return V[used], new_id[F]


def extrude(P: np.ndarray, F: np.ndarray, half_thickness: float, layers: int) -> tuple[np.ndarray, np.ndarray]:
    """Thicken a planar triangulated region into a closed slab ``|z| ≤ half_thickness``.

    Top and bottom are copies of the region; each boundary edge becomes a wall of
    ``layers`` quads, each split into four triangles around a centre vertex, so any
    symmetry of the planar triangulation is a symmetry of the slab, together with
    the mirror ``z → −z``. A region with ``h`` holes gives a surface of genus ``h``.
    """
    p = len(P)
    directed = directed_edges(F)
    present = {tuple(e) for e in directed.tolist()}
    boundary = np.array([e for e in directed.tolist() if (e[1], e[0]) not in present], dtype=np.int64)
    z = np.linspace(half_thickness, -half_thickness, layers + 1)
    wall_vertices = np.unique(boundary)
    level_id = {}
    points = [np.column_stack([P, np.full(p, z[0])]), np.column_stack([P, np.full(p, z[-1])])]
    for level in range(layers + 1):
        if level == 0:
            level_id[0] = np.arange(p)
        elif level == layers:
            level_id[layers] = p + np.arange(p)
        else:
            ids = np.full(p, -1)
            ids[wall_vertices] = sum(len(x) for x in points) + np.arange(len(wall_vertices))
            points.append(np.column_stack([P[wall_vertices], np.full(len(wall_vertices), z[level])]))
            level_id[level] = ids
    faces = [F, F[:, ::-1] + p]
    a, b = boundary[:, 0], boundary[:, 1]
    mid = (P[a] + P[b]) / 2
    for level in range(layers):
        start = sum(len(x) for x in points)
        points.append(np.column_stack([mid, np.full(len(mid), (z[level] + z[level + 1]) / 2)]))
        c = start + np.arange(len(mid))
        ta, tb = level_id[level][a], level_id[level][b]
        ba, bb = level_id[level + 1][a], level_id[level + 1][b]
        faces += [np.column_stack([c, tb, ta]), np.column_stack([c, bb, tb]),
                  np.column_stack([c, ba, bb]), np.column_stack([c, ta, ba])]
    return np.vstack(points), np.concatenate(faces).astype(np.int64)
