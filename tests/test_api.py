"""The library as the field uses it: arrays in, (L, M) sparse, results read from their file alone, vertex ids
checked, short reprs, names, py.typed, and the trimesh / pyFM adapters (skipped where those are not installed)."""

from __future__ import annotations

import importlib
import importlib.resources
import importlib.util
import re

import numpy as np
import pytest
import scipy.linalg
import scipy.sparse as sp

import gisif
from gisif.errors import MissingExtraError, ParameterError, ShapeFileError
from gisif.synthetic import sphere, star

from .conftest import ROOT

needs_trimesh = pytest.mark.skipif(importlib.util.find_spec("trimesh") is None, reason="needs trimesh")
needs_pyfm = pytest.mark.skipif(importlib.util.find_spec("pyFM") is None, reason="needs pyFM (pyfmaps)")


@pytest.fixture(scope="module")
def small():
    """The exact star at resolution 1 (182 vertices), analyzed with k = 30."""
    return gisif.analyze(star(1).shape, k=30)


# -- arrays in, (L, M) out ------------------------------------------------------------------------------

@pytest.mark.parametrize("mass", ["voronoi", "barycentric"])
def test_laplace_beltrami_takes_arrays(mass):
    shape = sphere(2).shape
    L, s = gisif.laplace_beltrami(shape.V, shape.F, mass=mass)
    L0, s0 = gisif.laplace_beltrami(shape, mass=mass)
    assert (L != L0).nnz == 0 and np.array_equal(s, s0)


def test_laplace_beltrami_of_vertices_alone_is_a_point_cloud_operator():
    V = sphere(2).shape.V
    L, s = gisif.laplace_beltrami(V)
    assert L.shape == (len(V), len(V)) and np.all(s > 0)
    with pytest.raises(ParameterError, match="point cloud has no faces"):
        gisif.laplace_beltrami(V, operator="cotangent")


def test_stiffness_and_mass_gives_the_spectrum_dense_lapack_gives():
    shape = sphere(2).shape
    L, M = gisif.stiffness_and_mass(shape.V, shape.F)
    assert sp.issparse(M) and (M - sp.diags(M.diagonal())).nnz == 0
    dense = scipy.linalg.eigh(L.toarray(), M.toarray(), eigvals_only=True)[:10]
    ours = gisif.eigenpairs(L, M.diagonal(), k=10).eigenvalues
    assert np.allclose(ours, dense, rtol=1e-9, atol=1e-9 * dense[-1])


@needs_pyfm
def test_stiffness_and_mass_is_pyfms_operator():
    from pyFM.mesh import TriMesh

    shape = sphere(3).shape
    mesh = TriMesh(shape.V, shape.F)
    mesh.process(k=10)
    L, M = gisif.stiffness_and_mass(shape.V, shape.F, mass="barycentric")  # pyFM's lumped mass
    scale = abs(L).max()
    assert abs(L - mesh.stiffness).max() <= 1e-12 * scale and abs(M - mesh.mass).max() <= 1e-12 * M.max()


# -- analyze(V, F, name=...) -------------------------------------------------------------------------------

def test_analyze_names_an_array_shape(tmp_path):
    shape = star(1).shape
    a = gisif.analyze(shape.V, shape.F, name="bunny", k=20)
    assert a.shape.name == "bunny"
    assert sorted(p.name for p in gisif.write_analysis(a, tmp_path).values()) == ["bunny.json", "bunny.npz",
                                                                                   "bunny.ply"]
    assert gisif.analyze(shape, name="renamed", k=20).shape.name == "renamed"
    with pytest.raises(ParameterError, match="name"):
        gisif.analyze(shape, name=3, k=20)


# -- read_analysis from the file alone --------------------------------------------------------------------

def test_read_analysis_needs_only_the_file(small, tmp_path):
    paths = gisif.write_analysis(small, tmp_path)
    back = gisif.read_analysis(paths["npz"])
    assert back.shape.name == small.shape.name
    assert np.array_equal(back.shape.V, small.shape.V) and np.array_equal(back.shape.F, small.shape.F)
    assert np.array_equal(back.gisifs, small.gisifs) and np.array_equal(back.groups, small.groups)
    assert back.orbit(0).ids.tolist() == small.orbit(0).ids.tolist()


def test_read_analysis_checks_a_given_shape(small, tmp_path):
    paths = gisif.write_analysis(small, tmp_path)
    assert gisif.read_analysis(paths["npz"], small.shape).shape is small.shape
    moved = gisif.Shape(small.shape.V + 0.01 * small.shape.diameter, small.shape.F, "star")
    with pytest.raises(ShapeFileError, match="other vertex positions"):
        gisif.read_analysis(paths["npz"], moved)
    assert gisif.read_analysis(paths["npz"], moved, check=False).shape is moved
    other = star(2).shape
    with pytest.raises(ShapeFileError, match="holds 182 vertices"):
        gisif.read_analysis(paths["npz"], other)
    with pytest.raises(ParameterError, match="path first"):
        gisif.read_analysis(small.shape, paths["npz"])


def test_read_analysis_of_a_file_without_vertices_asks_for_the_shape(small, tmp_path):
    paths = gisif.write_analysis(small, tmp_path)
    arrays = dict(np.load(paths["npz"]))
    del arrays["vertices"], arrays["faces"]
    np.savez(paths["npz"], **arrays)
    with pytest.raises(ShapeFileError, match="pass the shape"):
        gisif.read_analysis(paths["npz"])
    assert gisif.read_analysis(paths["npz"], small.shape).shape.n_vertices == 182


# -- vertex ids --------------------------------------------------------------------------------------------

@pytest.mark.parametrize("bad", [-1, 182, 10**6, 1.5, 2.0, True, "3", None])
def test_orbit_and_sfd_refuse_what_is_not_a_vertex_id(small, bad):
    for method in (small.orbit, small.sfd):
        with pytest.raises(ParameterError, match=r"source = .* is not a vertex id; pass an integer in 0\.\.181"):
            method(bad)


def test_orbit_and_sfd_take_numpy_integers(small):
    assert small.orbit(np.int32(5)).source == 5 and small.sfd(np.int64(181)).shape == (182,)


# -- reprs ---------------------------------------------------------------------------------------------------

def symmetries_of(n: int, g: int) -> gisif.Symmetries:
    maps = np.tile(np.arange(n), (g, 1))
    return gisif.Symmetries(maps, np.zeros((g, 4, 4)), np.ones(g, int), np.zeros(g, bool), np.zeros(g, int),
                            np.zeros(g), np.zeros(g), np.ones(g), np.zeros((g, g), int), 1.5e-7, "C1")


def test_reprs_are_short_and_show_shapes_not_values(small):
    reprs = {"Shape": repr(small.shape), "Analysis": repr(small), "Spectrum": repr(small.spectrum),
             "Symmetries": repr(symmetries_of(small.shape.n_vertices, 2)),
             "point cloud": repr(gisif.Shape(small.shape.V, name="cloud"))}
    for kind, text in reprs.items():
        assert len(text.splitlines()) <= 3 and len(text) < 300, kind
        assert text.startswith("<gisif.") and "[" not in text, kind  # no array printed
    assert reprs["Shape"] == "<gisif.Shape(name='star', V.shape=(182, 3), F.shape=(360, 3))>"
    assert "eigenvectors.shape=(182, 30)" in reprs["Spectrum"]
    assert "maps.shape=(2, 182)" in reprs["Symmetries"] and "F=None" in reprs["point cloud"]


# -- names, py.typed --------------------------------------------------------------------------------------

def resolves(dotted: str) -> bool:
    """Whether ``gisif.a.b.c`` names a module or an attribute of one."""
    parts = dotted.split(".")
    for cut in range(len(parts), 0, -1):
        try:
            value = importlib.import_module(".".join(parts[:cut]))
        except ImportError:
            continue
        try:
            for part in parts[cut:]:
                value = getattr(value, part)
        except AttributeError:
            return False
        return True
    return False


DOCUMENTS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]


@pytest.mark.parametrize("document", DOCUMENTS, ids=lambda p: p.name)
def test_every_gisif_name_the_docs_mention_exists(document):
    names = set(re.findall(r"(?<![/\w.-])gisif(?:\.[A-Za-z_][A-Za-z0-9_]*)+", document.read_text()))  # not in a URL
    assert [name for name in sorted(names) if not resolves(name)] == []


def test_every_error_the_readme_lists_is_exported():
    text = (ROOT / "README.md").read_text()
    listed = re.search(r"Errors derive from `gisif.GisifError` \(([^)]*)\)", text).group(1)
    names = re.findall(r"`(\w+)`", listed)
    assert "MissingExtraError" in names
    for name in names:
        assert issubclass(getattr(gisif, name), gisif.GisifError) and name in gisif.__all__


def test_the_package_is_typed():
    assert importlib.resources.files("gisif").joinpath("py.typed").is_file()


# -- adapters ----------------------------------------------------------------------------------------------

@needs_trimesh
def test_trimesh_round_trip_keeps_vertex_order(small):
    import trimesh

    mesh = gisif.to_trimesh(small)
    assert isinstance(mesh, trimesh.Trimesh)
    assert np.array_equal(mesh.vertices, small.shape.V) and np.array_equal(mesh.faces, small.shape.F)
    back = gisif.from_trimesh(mesh, name="again")
    assert back.name == "again" and np.array_equal(back.V, small.shape.V) and np.array_equal(back.F, small.shape.F)
    cloud = gisif.to_trimesh(gisif.Shape(small.shape.V))
    assert isinstance(cloud, trimesh.PointCloud) and gisif.from_trimesh(cloud).is_point_cloud


@needs_trimesh
def test_from_trimesh_keeps_the_name_and_refuses_a_scene(tmp_path):
    import trimesh

    gisif.write_mesh(tmp_path / "ball.off", sphere(1).shape)
    loaded = trimesh.load(tmp_path / "ball.off", process=False)
    assert np.array_equal(gisif.from_trimesh(loaded).F, sphere(1).shape.F)
    assert gisif.from_trimesh(gisif.to_trimesh(sphere(1).shape)).name == sphere(1).shape.name
    with pytest.raises(ParameterError, match="Scene"):
        gisif.from_trimesh(trimesh.Scene([loaded]))


@needs_pyfm
def test_to_pyfm_hands_over_the_spectrum(small):
    mesh = gisif.to_pyfm(small)
    mesh.process(k=20)  # the analysis has 30: no new solve
    assert np.array_equal(mesh.eigenvectors, small.spectrum.eigenvectors[:, :20])
    assert np.allclose(mesh.mass.diagonal(), small.spectrum.mass, rtol=1e-12)
    f = small.gisifs[:, 1]
    assert np.allclose(mesh.project(f), small.spectrum.eigenvectors[:, :20].T @ (small.spectrum.mass * f))
    back = gisif.from_pyfm(mesh)
    assert back.name == "star" and np.array_equal(back.F, small.shape.F)
    with pytest.raises(ParameterError, match="needs faces"):
        gisif.to_pyfm(gisif.Shape(small.shape.V))


@needs_pyfm
def test_pyfm_preprocess_with_k_process_needs_no_second_solve(monkeypatch):
    """Issue 38: pyFM's ``preprocess()`` asks for 200 pairs by default and solved again (47.5 s against 4.0 s on a
    5k shape); with ``k_process`` and ``k_descr`` as ``to_pyfm``'s docstring says, pyFM computes no spectrum."""
    from pyFM.functional import FunctionalMapping
    from pyFM.mesh import TriMesh

    a = gisif.analyze(star(1).shape, k=30, solve_k=50)
    mesh = gisif.to_pyfm(a)
    assert mesh.eigenvalues.size == 50  # every solved pair is handed over

    def no_solve(self, *args, **kwargs):
        raise AssertionError("pyFM solved the spectrum again")

    monkeypatch.setattr(TriMesh, "compute_spectrum", no_solve)
    k = mesh.eigenvalues.size
    model = FunctionalMapping(mesh, gisif.to_pyfm(a)).preprocess(k_process=k, k_descr=k, n_descr=10)
    assert np.array_equal(model.mesh1.eigenvectors, a.extended.eigenvectors)


def test_adapters_say_what_they_need(monkeypatch, small):
    for module in ("trimesh", "pyFM", "pyFM.mesh"):
        monkeypatch.setitem(__import__("sys").modules, module, None)
    with pytest.raises(MissingExtraError, match="to_trimesh needs trimesh: pip install trimesh"):
        gisif.to_trimesh(small)
    with pytest.raises(MissingExtraError, match="to_pyfm needs pyfmaps: pip install pyfmaps"):
        gisif.to_pyfm(small)


@needs_trimesh
def test_adapters_refuse_other_objects():
    with pytest.raises(ParameterError, match="mesh = ndarray must be a trimesh"):
        gisif.from_trimesh(np.zeros((3, 3)))
    with pytest.raises(ParameterError, match="shape = str must be a gisif Shape or Analysis"):
        gisif.to_trimesh("bunny.obj")
