"""Geodesic distances by the heat method (potpourri3d), prefactored once per shape."""

from __future__ import annotations

import numpy as np


class GeodesicDistances:
    """Single- and multi-source geodesic distances on a mesh or a point cloud.

    Examples
    --------
    >>> from gisif.synthetic import sphere
    >>> d = GeodesicDistances(sphere(3).shape).from_vertex(0)
    >>> round(float(d.max()), 1)  # half a great circle
    3.1
    """

    def __init__(self, shape):
        import potpourri3d as pp3d

        if shape.F is None:
            self._solver = pp3d.PointCloudHeatSolver(shape.V)
        else:
            self._solver = pp3d.MeshHeatMethodDistanceSolver(shape.V, shape.F)

    def from_vertex(self, i: int) -> np.ndarray:
        """(n,) geodesic distance from vertex ``i`` (the heat method's tiny negative values clipped to 0)."""
        return np.maximum(np.asarray(self._solver.compute_distance(int(i))), 0.0)

    def from_set(self, ids) -> np.ndarray:
        """(n,) geodesic distance to the nearest of the vertices ``ids`` (clipped at 0)."""
        return np.maximum(np.asarray(self._solver.compute_distance_multisource([int(i) for i in ids])), 0.0)
