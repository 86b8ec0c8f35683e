"""Heat-method geodesics on the intrinsic Delaunay triangulation: right on obtuse meshes, batched, as potpourri3d."""

import numpy as np
import potpourri3d as pp3d

from gisif.shapes.geodesics import GeodesicDistances, halfedge_twins, intrinsic_delaunay
from gisif.shapes.shape import Shape
from gisif.synthetic import sphere


def sliver_plane(n: int = 24, skew: float = 0.45) -> Shape:
    """A flat unit square split into triangles that are mostly obtuse (each row of vertices shifted by ``skew``
    of a cell): in the plane the geodesic distance is the Euclidean one."""
    xs = np.arange(n + 1) / n
    V = np.array([[x + skew * (j % 2) / n, j / n, 0.0] for j in range(n + 1) for x in xs])
    V[:, 0] = np.clip(V[:, 0], 0, 1)
    F = []
    for j in range(n):
        for i in range(n):
            a, b, c, d = j * (n + 1) + i, j * (n + 1) + i + 1, (j + 1) * (n + 1) + i, (j + 1) * (n + 1) + i + 1
            F += [[a, b, d], [a, d, c]]
    return Shape(V * [1.0, 0.05, 1.0], np.array(F), "slivers")  # squashed: long thin obtuse triangles


def test_distances_on_an_obtuse_flat_mesh_are_euclidean():
    s = sliver_plane()
    g = GeodesicDistances(s)
    source = len(s.V) // 2
    d = g.from_vertex(source)
    euclid = np.linalg.norm(s.V - s.V[source], axis=1)
    plain = pp3d.MeshHeatMethodDistanceSolver(s.V, s.F, use_robust=False).compute_distance(source)
    ours, theirs = np.abs(d - euclid).mean(), np.abs(plain - euclid).mean()
    # the plain cotangent heat method is far off (0.39 of the largest distance on average; measured 0.027 here, the
    # boundary treated as Neumann only)
    assert ours < 0.1 * theirs and ours < 0.05 * euclid.max()


def test_intrinsic_flips_make_every_edge_delaunay_and_keep_the_faces():
    s = sliver_plane(8)
    lengths = np.linalg.norm(s.V[np.roll(s.F, -1, axis=1)] - s.V[s.F], axis=2)
    F, L = intrinsic_delaunay(s.F, lengths, halfedge_twins(s.F))
    assert F.shape == s.F.shape and set(F.ravel()) == set(s.F.ravel())
    a, b, c = L[:, 1], L[:, 2], L[:, 0]  # the angle at corner 0 is opposite halfedge 1 (corner 1 → 2)
    assert np.all(a < b + c + 1e-12)  # every face is still a triangle
    twin = halfedge_twins(F)
    assert twin is not None and (twin >= 0).sum() == (halfedge_twins(s.F) >= 0).sum()


def test_batched_distances_are_the_single_ones_and_match_potpourri3d():
    s = sphere(3).shape
    g = GeodesicDistances(s)
    ids = [0, 17, 400]
    batch = np.vstack(list(g.from_vertices(ids)))
    assert np.allclose(batch, np.vstack([g.from_vertex(i) for i in ids]))
    robust = pp3d.MeshHeatMethodDistanceSolver(s.V, s.F)
    assert np.abs(batch - np.vstack([robust.compute_distance(i) for i in ids])).max() < 1e-3
    assert np.allclose(g.from_set([0, 400]), batch[[0, 2]].min(axis=0))


def test_non_manifold_meshes_and_point_clouds_fall_back_to_potpourri3d():
    V = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1]])
    F = np.array([[0, 1, 2], [1, 0, 3], [0, 1, 4]])  # three faces on edge 0–1
    assert halfedge_twins(F) is None
    g = GeodesicDistances(Shape(V, F))
    assert g._mesh is None and g.from_vertex(0)[1] > 0.5
    cloud = sphere(2).shape.V
    assert GeodesicDistances(Shape(cloud)).from_vertex(0).max() > 2.5
