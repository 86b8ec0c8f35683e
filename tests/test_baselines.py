"""The AGD baseline's image map (gisif.experiments.baselines.agd_images)."""

import numpy as np
import scipy.sparse as sp

from gisif.experiments.baselines import agd, agd_images
from gisif.shapes.geodesics import GeodesicDistances
from gisif.spectral.operators import lumped_mass
from gisif.symmetry.minima import local_minima, neighbourhood_graph
from gisif.synthetic import creature


def path(n):
    V = np.column_stack([np.arange(n, dtype=float) - (n - 1) / 2, np.zeros(n), np.zeros(n)])
    return V, sp.diags([np.ones(n - 1), np.ones(n - 1)], [-1, 1], format="csr")


def test_agd_images_pick_the_closest_valued_minimum_outside_the_basin():
    V, graph = path(7)
    values = np.array([3.0, 2.0, 1.0, 0.0, 1.1, 2.2, 2.9])  # near-mirror x → -x
    assert agd_images(values, graph, [0, 1, 2, 6], V, basin=0.5).tolist() == [6, 5, 4, 0]
    # the source's own neighbour is in its basin: the next best minimum outside it wins
    assert agd_images(values, graph, [4], V, basin=1.5).tolist() == [2]


def test_agd_images_fall_back_when_no_minimum_lies_outside_the_basin():
    V, graph = path(4)
    values = np.array([0.0, 1.0, 2.0, 3.0])  # monotone: the only minimum of |v − v(p)| is p
    assert agd_images(values, graph, [0], V, basin=0.5).tolist() == [1]  # closest value beyond the basin
    assert agd_images(values, graph, [1], V, basin=10.0).tolist() == [1]  # nothing beyond it: the source


def test_agd_images_accept_several_columns():
    V, graph = path(5)
    values = np.column_stack([np.abs(V[:, 0]), V[:, 0] ** 2])
    assert agd_images(values, graph, [0, 1], V, basin=0.5).tolist() == [4, 3]


def test_agd_images_on_the_creature_land_on_the_same_agd_level():
    c = creature(1)
    shape = c.shape
    geodesics = GeodesicDistances(shape)
    average = agd(geodesics, lumped_mass(shape.V, shape.F), samples=None)
    graph = neighbourhood_graph(shape)
    sources = np.arange(0, shape.n_vertices, 37)
    basin = 0.1 * shape.diameter
    images = agd_images(average, graph, sources, shape.V, basin)
    assert np.all(np.linalg.norm(shape.V[images] - shape.V[sources], axis=1) > basin)
    spread = average.max() - average.min()
    # each image is a local minimum of |AGD − AGD(p)| and, on an exactly symmetric shape, nearly on p's level
    assert np.median(np.abs(average[images] - average[sources])) < 0.02 * spread
    for p, q in zip(sources, images):
        assert q in local_minima(np.abs(average - average[p]), graph)
