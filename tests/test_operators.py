import numpy as np
import pytest

from gisif.errors import ParameterError
from gisif.analysis.params import MASSES, OPERATORS
from gisif.spectral.operators import BUILDERS, MASS_TYPES, cotangent_stiffness, laplace_beltrami, lumped_mass
from gisif.synthetic import sphere, star


@pytest.fixture(scope="module")
def mesh():
    return star(2).shape


def test_the_choices_name_the_operators_and_masses_that_are_built():
    assert list(OPERATORS) == list(BUILDERS) and MASSES == tuple(MASS_TYPES)


def test_stiffness_is_symmetric_psd_with_constant_kernel(mesh):
    L = cotangent_stiffness(mesh.V, mesh.F)
    assert abs(L - L.T).max() < 1e-12
    assert abs(L @ np.ones(mesh.n_vertices)).max() < 1e-10
    x = np.random.default_rng(1).standard_normal((mesh.n_vertices, 5))
    assert np.all(np.einsum("ij,ij->j", x, L @ x) > 0)
    assert np.all(L.diagonal() > 0)


@pytest.mark.parametrize("kind", ["voronoi", "barycentric"])
def test_mass_sums_to_surface_area(mesh, kind):
    V, F = mesh.V, mesh.F
    area = 0.5 * np.linalg.norm(np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]]), axis=1).sum()
    s = lumped_mass(V, F, kind)
    assert np.all(s > 0)
    assert s.sum() == pytest.approx(area, rel=1e-12)


def test_voronoi_and_barycentric_differ_on_irregular_mesh(mesh):
    assert not np.allclose(lumped_mass(mesh.V, mesh.F, "voronoi"), lumped_mass(mesh.V, mesh.F, "barycentric"))


def test_unknown_mass_is_a_parameter_error(mesh):
    with pytest.raises(ParameterError, match="mass = 'full' is not one of"):
        lumped_mass(mesh.V, mesh.F, "full")


def test_point_cloud_needs_a_point_operator():
    from gisif.shapes.shape import Shape

    with pytest.raises(ParameterError, match="point cloud"):
        laplace_beltrami(Shape(sphere(1).shape.V), operator="cotangent")
    with pytest.raises(ParameterError, match="operator = 'fem' is not one of"):
        laplace_beltrami(sphere(1).shape, operator="fem")
