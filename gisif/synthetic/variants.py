"""Realistic variants of the exact synthetic shapes: remeshed tessellations and point clouds."""

from __future__ import annotations

import igl

from ..experiments.perturb import remesh
from ..shapes.shape import Shape
from .point_groups import SymmetricShape, nearest_vertex_maps


def remeshed(symmetric: SymmetricShape, edge_length: float | None = None, iterations: int = 10) -> SymmetricShape:
    """The same surface with an isotropic tessellation that is not symmetric (pymeshlab).

    Parameters
    ----------
    symmetric : SymmetricShape
        An exact synthetic shape.
    edge_length : float, optional
        Target edge length; the exact mesh's mean edge length by default.
    iterations : int
        Remeshing iterations.

    Returns
    -------
    SymmetricShape
        ``exact=False``; its maps send each vertex to the vertex nearest its image.

    Examples
    --------
    >>> from gisif.synthetic import torus
    >>> r = remeshed(torus(1))
    >>> r.exact, r.order
    (False, 32)
    """
    new, _ = remesh(symmetric.shape, edge_length, iterations)
    return nearest_vertex_maps(new, symmetric.matrices, symmetric.names)


def as_point_cloud(symmetric: SymmetricShape) -> SymmetricShape:
    """The shape's vertices as a point cloud; the vertex permutations stay exact.

    Examples
    --------
    >>> from gisif.synthetic import cone
    >>> cone(1).shape.is_point_cloud, as_point_cloud(cone(1)).shape.is_point_cloud
    (False, True)
    """
    shape = symmetric.shape
    cloud = Shape(shape.V, None, name=f"{shape.name}_points")
    return SymmetricShape(cloud, symmetric.matrices, symmetric.perms, symmetric.names, symmetric.exact)


def sampled_point_cloud(symmetric: SymmetricShape, count: int, seed: int = 0) -> SymmetricShape:
    """``count`` points sampled uniformly by area (not symmetric), with nearest-point maps.

    Examples
    --------
    >>> from gisif.synthetic import sphere
    >>> sampled_point_cloud(sphere(2), 500).shape.n_vertices
    500
    """
    shape = symmetric.shape
    _, _, points = igl.random_points_on_mesh(count, shape.V, shape.F, seed)
    cloud = Shape(points, None, name=f"{shape.name}_sampled")
    return nearest_vertex_maps(cloud, symmetric.matrices, symmetric.names)
