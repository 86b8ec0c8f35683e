"""Point clouds: the point-based manifold-harmonics operator and the same pipeline as for meshes."""

import numpy as np
import pytest
from scipy.spatial import cKDTree

from gisif import Params
from gisif.analysis.pipeline import analyze
from gisif.app.cli import main
from gisif.errors import InvalidShapeError
from gisif.shapes.io import read_ply_fields, read_shape
from gisif.shapes.shape import Shape
from gisif.spectral.operators import local_voronoi_areas, point_cloud_laplacian
from gisif.synthetic import creature, sampled_point_cloud, star

from .conftest import SYNTHETIC, shared_file


@pytest.fixture(scope="module")
def sphere_cloud():
    rng = np.random.default_rng(7)
    P = rng.normal(size=(10_000, 3))
    return Shape(P / np.linalg.norm(P, axis=1, keepdims=True), name="sphere_cloud")


def test_voronoi_areas_of_a_uniform_sample_add_up_to_the_area(sphere_cloud):
    from scipy.spatial import SphericalVoronoi

    areas = local_voronoi_areas(sphere_cloud.V)
    assert areas.sum() == pytest.approx(4 * np.pi, rel=0.02)
    exact = SphericalVoronoi(sphere_cloud.V).calculate_areas()
    assert np.corrcoef(areas, exact)[0, 1] > 0.95


def test_operator_is_symmetric_psd(sphere_cloud):
    K, mass = point_cloud_laplacian(sphere_cloud.V[:3000])
    assert abs(K - K.T).max() < 1e-12
    assert abs(K @ np.ones(K.shape[0])).max() < 1e-9 * abs(K).max()
    assert np.all(mass > 0)


@pytest.mark.slow
def test_random_sphere_sample_spectrum(sphere_cloud):
    a = analyze(sphere_cloud, k=30, eps=1.0, m=5)
    ev = a.spectrum.eigenvalues
    l = np.floor(np.sqrt(np.arange(1, 26))).astype(int)
    np.testing.assert_allclose(ev[1:26], l * (l + 1), rtol=0.05)
    assert a.multiplicities[:5].tolist() == [1, 3, 5, 7, 9]
    assert a.params.operator == "pbmh"


@pytest.mark.slow
@pytest.mark.parametrize("make", [lambda: creature(3), lambda: star(4)], ids=["creature", "star"])
def test_cloud_gisifs_match_the_mesh_gisifs(make):
    symmetric = make()
    paper = Params.paper(k=30, m=10)  # automatic grouping splits one pair of the sampled star's cloud
    mesh = analyze(symmetric.shape, params=paper)
    cloud_shape = sampled_point_cloud(symmetric, 8000, seed=1).shape
    cloud = analyze(cloud_shape, params=paper)
    assert cloud.multiplicities[:11].tolist() == mesh.multiplicities[:11].tolist()
    nearest = cKDTree(cloud_shape.V).query(symmetric.shape.V)[1]
    for g in range(1, 11):
        assert np.corrcoef(mesh.gisifs[:, g], cloud.gisifs[nearest, g])[0, 1] >= 0.95


def test_tufted_operator_on_a_cloud():
    cloud = sampled_point_cloud(creature(2), 3000, seed=2).shape
    a = analyze(cloud, k=20, m=5, operator="tufted")
    assert a.params.operator == "tufted" and np.isfinite(a.gisifs).all()


def test_duplicate_points_are_an_error():
    P = np.random.default_rng(0).normal(size=(200, 3))
    with pytest.raises(InvalidShapeError, match="repeat the position"):
        analyze(Shape(np.vstack([P, P[:3]])), k=10)


def test_far_outliers_are_named(sphere_cloud):
    P = np.vstack([sphere_cloud.V[:2000], [[50.0, 0, 0], [0, 80.0, 0]]])
    with pytest.raises(InvalidShapeError, match="cut off.*2000, 2001"):
        analyze(Shape(P), k=10)


def test_fewer_points_than_k():
    with pytest.raises(InvalidShapeError, match="pass k <= "):
        analyze(Shape(np.random.default_rng(1).normal(size=(50, 3))), k=100)


def test_readers(tmp_path):
    P = np.random.default_rng(3).normal(size=(20, 3))
    N = P / np.linalg.norm(P, axis=1, keepdims=True)
    rows = np.hstack([P, N])
    (tmp_path / "a.xyz").write_text("# comment\n" + "\n".join(" ".join(f"{x!r}" for x in r.tolist()) for r in rows))
    (tmp_path / "b.pts").write_text("20\n" + "\n".join(" ".join(f"{x!r}" for x in r.tolist()) for r in P))
    np.save(tmp_path / "c.npy", P)
    for name in ("a.xyz", "b.pts", "c.npy"):
        shape = read_shape(tmp_path / name)
        assert shape.is_point_cloud
        np.testing.assert_array_equal(shape.V, P)
    np.testing.assert_array_equal(read_shape(tmp_path / "a.xyz").normals, N)
    (tmp_path / "bad.xyz").write_text("1 2 3\n4 5\n")
    from gisif.errors import ShapeFileError

    with pytest.raises(ShapeFileError, match="same number"):
        read_shape(tmp_path / "bad.xyz")


def test_mesh_as_points():
    shape = read_shape(SYNTHETIC / "creature.off", as_points=True)
    assert shape.is_point_cloud and shape.n_vertices == read_shape(SYNTHETIC / "creature.off").n_vertices


def test_analyze_cloud_writes_the_same_outputs(tmp_path, capsys):
    assert main(["analyze", str(SYNTHETIC / "creature.off"), "--as-points", "--k", "20", "--m", "5",
                 "--out", str(tmp_path)]) == 0
    data = np.load(tmp_path / "creature.npz")
    assert data["gisifs"].shape[0] == data["sfe"].shape[0] == 1442
    fields = read_ply_fields(tmp_path / "creature.ply")
    assert "gisif_001" in fields and "sfe_004" in fields
    assert read_shape(tmp_path / "creature.ply").is_point_cloud


@pytest.mark.slow
def test_shared_chameleon_end_to_end(tmp_path, capsys):
    path = shared_file("pointclouds/chameleon.xyz")
    assert main(["analyze", str(path), "--out", str(tmp_path)]) == 0
    data = np.load(tmp_path / "chameleon.npz")
    assert data["eigenvalues"].shape == (100,) and np.isfinite(data["sfe"]).all()
