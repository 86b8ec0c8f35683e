"""gisif.symmetry.applications and minima: symmetry orbits (automatic threshold, verified maps) and the
symmetry-aware segmentation."""

import json

import numpy as np
import pytest

from gisif.analysis.pipeline import analyze
from gisif.app.cli import main
from gisif.errors import ParameterError
from gisif.experiments.evaluate import invariance_errors, orbit_precision_recall, segmentation_symmetry
from gisif.shapes.geodesics import GeodesicDistances
from gisif.shapes.io import read_shape, read_vts
from gisif.spectral.operators import laplace_beltrami
from gisif.symmetry.applications.orbits import SOURCE_BASIN, symmetry_orbit
from gisif.symmetry.applications.segmentation import segment, segment_analysis, smooth_embedding
from gisif.symmetry.minima import local_minima, neighbourhood_graph, orbit_threshold
from gisif.symmetry.mirror import accepted_mirror
from gisif.symmetry.params import SymmetryParams
from gisif.synthetic import creature

from ..conftest import shared_file


def orbit_sizes(symmetric, source):
    return len(set(symmetric.perms[:, source].tolist()))


SETTINGS = pytest.mark.parametrize("settings", [{}, {"eps": "auto", "select": "auto"}], ids=["paper", "auto"])


@SETTINGS  # the library's defaults are the paper's; orbits, segment, mirror and evaluate default to auto
def test_star_orbits_of_sizes_5_10_20_20(exact_star, settings):
    a = analyze(exact_star.shape, **settings)
    graph = neighbourhood_graph(exact_star.shape)
    sizes = np.array([orbit_sizes(exact_star, i) for i in range(exact_star.shape.n_vertices)])
    V = exact_star.shape.V
    tip = int(np.argmax(V[:, 0]))  # an arm tip on the rim
    on_mirror = int(np.flatnonzero((sizes == 10))[0])
    generic = np.flatnonzero(sizes == 20)
    sources = [tip, on_mirror, int(generic[0]), int(generic[len(generic) // 2])]
    geodesics = GeodesicDistances(exact_star.shape)
    found_sizes = []
    for s in sources:
        orbit = symmetry_orbit(a.sfe, graph, s)
        found_sizes.append(len(orbit.ids))
        p, r = orbit_precision_recall(orbit.ids, exact_star.perms[:, s], geodesics, a.spectrum.area)
        assert (p, r) == (1.0, 1.0)
        assert set(orbit.ids.tolist()) == set(exact_star.perms[:, s].tolist())
        assert orbit.confidence.min() > 0.99
    assert found_sizes == [5, 10, 20, 20]


def test_local_minima_and_threshold():
    from gisif.shapes.shape import Shape

    line = Shape(np.column_stack([np.arange(5.0), np.zeros(5), np.zeros(5)]))
    graph = neighbourhood_graph(line, k=2)
    assert local_minima(np.array([0.0, 1, 2, 1, 0.5]), graph).tolist() == [0, 4]
    assert orbit_threshold(np.array([0.0]), 1e-9) == 1e-9


def test_segmentation_is_symmetric_and_seeded(exact_star):
    a = analyze(exact_star.shape)
    labels = segment(a.sfe, 6, seed=3)
    assert np.array_equal(labels, segment(a.sfe, 6, seed=3))
    assert segmentation_symmetry(labels, exact_star.perms) == 1.0
    assert len(np.unique(labels)) == 6


def test_smoothing_keeps_invariance_and_constants(exact_star):
    a = analyze(exact_star.shape)
    L, s = laplace_beltrami(exact_star.shape)
    smooth = smooth_embedding(a.sfe, L, s, 0.05 * np.sqrt(a.spectrum.area))
    assert invariance_errors(smooth, s, exact_star.perms).max() < 1e-8  # diffusion commutes with the symmetries
    assert np.abs(smooth - a.sfe).max() > 1e-3  # and does change the fields
    assert np.allclose(smooth_embedding(np.ones((len(s), 1)), L, s, 0.3), 1.0)
    labels = segment_analysis(a.symmetry_input(), 6, seed=3)
    assert segmentation_symmetry(labels, exact_star.perms) == 1.0
    assert np.array_equal(segment_analysis(a.symmetry_input(), 6, seed=3, smoothing=0), segment(a.sfe, 6, seed=3))
    with pytest.raises(ParameterError, match="smoothing"):
        segment_analysis(a.symmetry_input(), 6, smoothing=-0.1)


def test_orbit_threshold_ignores_the_source_zero():
    mirror_and_rest = np.array([0.002, 0.0081, 0.009, 0.0095, 0.011, 0.012])
    assert 0.002 < orbit_threshold(mirror_and_rest, 1e-9) < 0.0081
    exact = np.concatenate([np.full(19, 1e-13), [0.2, 0.21, 0.3]])  # an exact 20-point orbit
    assert 1e-9 < orbit_threshold(exact, 1e-9) < 0.2


def test_cat_orbits_hold_the_mirror():
    """tosca_cat0: before, every orbit was the source alone (the source's own 0 decided the threshold)."""
    shape = read_shape(shared_file("meshes/tosca_cat0.off"))
    a_ids = read_vts(shared_file("symmetry/tosca_cat0.vts"))
    b_ids = read_vts(shared_file("symmetry/tosca_cat0.sym.vts"))
    a = analyze(shape, eps="auto", select="auto")
    scale = np.sqrt(a.spectrum.area)
    graph = neighbourhood_graph(shape)
    far = np.flatnonzero(np.linalg.norm(shape.V[a_ids] - shape.V[b_ids], axis=1) > 0.15 * scale)[::100]
    for source, mirror in zip(a_ids[far], b_ids[far]):
        orbit = symmetry_orbit(a.sfe, graph, int(source), V=shape.V, basin=SOURCE_BASIN * scale)
        assert np.linalg.norm(shape.V[orbit.ids] - shape.V[mirror], axis=1).min() < 0.05 * scale


def test_orbits_take_the_verified_maps_only_without_an_exact_gap(exact_star):
    """A near symmetry's orbit is the source and its image under the given map; an exact one stays the SFD's."""
    from gisif.shapes.shape import Shape

    c = creature(2)
    rng = np.random.default_rng(0)
    scale = np.linalg.norm(np.ptp(c.shape.V, axis=0))
    noisy = Shape(c.shape.V + 2e-3 * scale * rng.standard_normal(c.shape.V.shape), c.shape.F, name="noisy")
    a = analyze(noisy, k=60, eps="auto", select="auto")
    source = int(np.argmax(np.linalg.norm(c.shape.V[c.perms[1]] - c.shape.V, axis=1)))  # far from the plane
    orbit = a.orbit(source, c.perms[1][None, :])
    assert orbit.by == "maps" and orbit.ids.tolist() == [source, int(c.perms[1][source])]
    assert orbit.confidence[0] == 1.0 and 0 <= orbit.confidence[1] <= 1
    n = exact_star.shape.n_vertices
    wrong = np.roll(np.arange(n), 7)[None, :]
    tip = int(np.argmax(exact_star.shape.V[:, 0]))
    star_orbit = analyze(exact_star.shape, k=60).orbit(tip, wrong)
    assert star_orbit.by == "sfd" and len(star_orbit.ids) == 5  # the exact gap decides; the map is not used


def test_cat_orbits_from_the_verified_mirror_are_the_source_and_its_mirror():
    """tosca_cat0 (no exact gap): with the accepted refined mirror map each orbit is two points, the second
    within 0.05·√area of the true mirror for nearly every far source; the library's orbit is the CLI's."""
    shape = read_shape(shared_file("meshes/tosca_cat0.off"))
    a_ids = read_vts(shared_file("symmetry/tosca_cat0.vts"))
    b_ids = read_vts(shared_file("symmetry/tosca_cat0.sym.vts"))
    a = analyze(shape, eps="auto", select="auto", solve_k=200)
    scale = np.sqrt(a.spectrum.area)
    maps = accepted_mirror(a.mirror_maps())
    assert maps is not None
    far = np.flatnonzero(np.linalg.norm(shape.V[a_ids] - shape.V[b_ids], axis=1) > 0.15 * scale)[::50]
    hits = []
    for source, mirror in zip(a_ids[far], b_ids[far]):
        orbit = a.orbit(int(source))
        assert orbit.by == "maps" and len(orbit.ids) == 2 and orbit.ids[0] == source
        assert np.all((orbit.confidence >= 0) & (orbit.confidence <= 1))
        hits.append(np.linalg.norm(shape.V[orbit.ids[1]] - shape.V[mirror]) < 0.05 * scale)
    assert np.mean(hits) > 0.9  # measured 1.0 (refined hit rate 1.000 on cat0)
    assert a.orbit(int(a_ids[far[0]]), mirror=False).by == "sfd"


def test_library_orbit_is_the_cli_orbit(tmp_path):
    """``Analysis.orbit``, ``gisif orbits`` and ``gisif evaluate`` find the same orbit for a source (issue 28: the
    library used the SFD rule, the CLI the verified mirror map)."""

    from gisif.shapes.io import write_mesh
    from gisif.shapes.shape import Shape

    c = creature(2)
    rng = np.random.default_rng(0)
    noisy = Shape(c.shape.V + 2e-3 * np.ptp(c.shape.V) * rng.standard_normal(c.shape.V.shape), c.shape.F, "noisy")
    path = tmp_path / "noisy.off"
    write_mesh(path, noisy)
    source = int(np.argmax(np.linalg.norm(c.shape.V[c.perms[1]] - c.shape.V, axis=1)))
    out = tmp_path / "o.json"
    assert main(["orbits", str(path), "--source", str(source), "--k", "60", "--refine-k", "60", "--no-cache",
                 "--out", str(out)]) == 0
    cli = json.loads(out.read_text())["orbits"][0]
    a = analyze(read_shape(path), k=60)
    library = a.orbit(source, params=SymmetryParams(refine_k=60))
    assert library.by == cli["by"] == "maps" and library.ids.tolist() == cli["ids"]
    assert library.ids[1] == c.perms[1][source]
