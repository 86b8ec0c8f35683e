import numpy as np
import pytest

from gisif.analysis.pipeline import analyze
from gisif.shapes.io import read_shape, read_symmetry
from gisif.shapes.topology import euler_characteristic
from gisif.synthetic import (
    BUNDLED,
    SHAPES,
    as_point_cloud,
    remeshed,
    sampled_point_cloud,
    sphere,
    star,
    wheel,
    write_symmetric_shape,
)

from .conftest import SYNTHETIC, needs_perturb


def is_group(perms):
    """Closed under composition and inverses, identity first."""
    n = perms.shape[1]
    assert np.array_equal(perms[0], np.arange(n))
    keys = {p.tobytes() for p in perms}
    for p in perms:
        for q in perms:
            assert p[q].tobytes() in keys
    return True


ORDERS = {"star": 20, "wheel": 24, "sphere": 120, "torus": 32, "rounded_box": 8, "cup": 2, "octopus": 16,
          "creature": 2, "bird": 2, "cone": 32, "ribbed_cone": 6}


@pytest.mark.parametrize("name", sorted(SHAPES))
def test_every_shape_is_a_closed_oriented_manifold_with_its_group(name):
    s = SHAPES[name](resolution=1)
    assert s.order == ORDERS[name]
    F = s.shape.F
    directed = np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]])
    assert len(np.unique(directed, axis=0)) == len(directed)  # each directed edge once: oriented manifold
    reverse = {tuple(e) for e in directed[:, ::-1].tolist()}
    assert all(tuple(e) in reverse for e in directed.tolist())  # every edge has its twin: closed
    genus = {"wheel": 6, "torus": 1, "cup": 1}.get(name, 0)
    assert euler_characteristic(s.shape) == 2 - 2 * genus
    V = s.shape.V
    volume = np.einsum("ij,ij->i", V[F[:, 0]], np.cross(V[F[:, 1]], V[F[:, 2]])).sum() / 6
    assert volume > 0  # outward normals
    assert s.exact and is_group(s.perms)


@pytest.mark.parametrize("make, order", [(lambda: star(2), 20), (lambda: sphere(2), 120)])
def test_groups_are_exact_and_closed(make, order):
    s = make()
    assert s.order == order
    assert s.names[0] == "identity"
    for R, perm in zip(s.matrices, s.perms):
        assert np.abs(s.shape.V @ R.T - s.shape.V[perm]).max() <= 1e-12 * s.shape.diameter
    assert is_group(s.perms)


def test_star_symmetries_map_faces_onto_faces():
    s = star(2)
    faces = {tuple(sorted(f)) for f in s.shape.F.tolist()}
    for perm in s.perms:
        assert {tuple(sorted(f)) for f in perm[s.shape.F].tolist()} == faces


def test_star_orbit_sizes():
    s = star(2)
    sizes = {len(set(s.perms[:, i])) for i in range(s.shape.n_vertices)}
    assert sizes == {2, 5, 10, 20}  # poles 2, tips/valleys on the rim 5, mirrors 10, generic 20


@pytest.mark.parametrize("spokes", [3, 5, 8])
def test_wheel_group_has_order_4n(spokes):
    w = wheel(spokes=spokes)
    assert w.order == 4 * spokes
    assert sum(name.startswith("mirror") for name in w.names) == spokes + 1
    sizes = {len(set(w.perms[:, i])) for i in range(w.shape.n_vertices)}
    assert max(sizes) == 4 * spokes and sizes <= {d for d in range(1, 4 * spokes + 1) if 4 * spokes % d == 0}


def test_orbit_sizes_divide_the_group_order():
    for name, make in SHAPES.items():
        s = make(resolution=1)
        for i in range(0, s.shape.n_vertices, 7):
            assert s.order % len(set(s.perms[:, i])) == 0, name


def test_star_has_five_mirrors_and_the_horizontal_one():
    names = star(1).names
    assert sum(n.startswith("mirror") for n in names) == 6
    assert sum(n.startswith("rotation") for n in names) == 4 + 5  # 4 about z, 5 half-turns


@pytest.mark.parametrize("filename", sorted(BUNDLED))
def test_data_synthetic_is_up_to_date(filename):
    """The committed files are what ``make synthetic`` makes, to rounding: numpy's sin/cos/pow kernels
    differ per CPU in the last bit, so vertices are compared relative to the diameter, faces and
    permutations exactly."""
    fresh = BUNDLED[filename]()
    committed = read_shape(SYNTHETIC / filename)
    stale = "data_synthetic/ is stale: run `make synthetic`"
    assert committed.V.shape == fresh.shape.V.shape, stale
    assert np.array_equal(committed.F, fresh.shape.F), stale
    assert np.abs(committed.V - fresh.shape.V).max() <= 1e-12 * fresh.shape.diameter, stale
    sidecar = read_symmetry(SYNTHETIC / f"{filename}.symmetry.npz")
    assert np.array_equal(sidecar["perms"], fresh.perms), stale
    assert sidecar["names"].tolist() == list(fresh.names), stale
    np.testing.assert_allclose(sidecar["matrices"], fresh.matrices, rtol=0, atol=1e-12)


def test_written_files_round_trip_to_full_precision(tmp_path):
    shape = BUNDLED["star.off"]()
    write_symmetric_shape(tmp_path / "star.off", shape)
    assert np.array_equal(read_shape(tmp_path / "star.off").V, shape.shape.V)
    assert np.array_equal(read_symmetry(tmp_path / "star.off.symmetry.npz")["perms"], shape.perms)


def test_bundled_files_keep_exact_symmetry():
    shape = read_shape(SYNTHETIC / "star.off")
    sym = read_symmetry(SYNTHETIC / "star.off.symmetry.npz")
    for R, perm in zip(sym["matrices"], sym["perms"]):
        assert np.abs(shape.V @ R.T - shape.V[perm]).max() <= 1e-12 * shape.diameter


def test_exact_star_spectrum_has_d5h_multiplicities_and_invariant_gisifs(star_analysis, exact_star):
    a = star_analysis
    assert set(a.multiplicities.tolist()) == {1, 2}
    assert a.groups[-1, 1] >= 99
    mass = a.spectrum.mass
    norms = np.sqrt(mass @ a.gisifs**2)
    worst = max((np.sqrt(mass @ (a.gisifs - a.gisifs[perm]) ** 2) / norms).max() for perm in exact_star.perms)
    assert worst < 1e-8


def test_rounded_box_has_simple_spectrum():
    a = analyze(SHAPES["rounded_box"](resolution=2).shape, k=50, eps=1e-4, m=5)
    assert set(a.multiplicities.tolist()) == {1}  # D2h has one-dimensional irreps only


@pytest.mark.slow
@needs_perturb
def test_remeshed_star_reproduces_the_exact_spectrum():
    exact = star(5)
    rough = remeshed(exact)
    assert not rough.exact and rough.order == 20
    a = analyze(exact.shape, k=21, m=5).spectrum.eigenvalues
    b = analyze(rough.shape, k=21, m=5).spectrum.eigenvalues
    np.testing.assert_allclose(b[1:21], a[1:21], rtol=0.01)
    # its maps are near-symmetries: each vertex lands within one edge of its image
    from gisif.experiments.perturb import mean_edge_length

    for R, perm in zip(rough.matrices, rough.perms):
        assert np.linalg.norm(rough.shape.V @ R.T - rough.shape.V[perm], axis=1).max() < mean_edge_length(rough.shape)


def test_point_clouds_keep_exact_permutations():
    cloud = as_point_cloud(SHAPES["cone"](resolution=1))
    assert cloud.shape.is_point_cloud and cloud.exact
    for R, perm in zip(cloud.matrices, cloud.perms):
        assert np.abs(cloud.shape.V @ R.T - cloud.shape.V[perm]).max() <= 1e-12 * cloud.shape.diameter
    sampled = sampled_point_cloud(SHAPES["bird"](resolution=1), 400, seed=3)
    assert sampled.shape.n_vertices == 400 and not sampled.exact
    again = sampled_point_cloud(SHAPES["bird"](resolution=1), 400, seed=3)
    np.testing.assert_array_equal(sampled.shape.V, again.shape.V)


def test_synth_command(tmp_path, capsys):
    from gisif.app.cli import main

    out = tmp_path / "wheel.off"
    assert main(["synth", "wheel", "--resolution", "1", "--out", str(out)]) == 0
    sym = read_symmetry(tmp_path / "wheel.off.symmetry.npz")
    assert sym["perms"].shape == (24, read_shape(out).n_vertices)
    assert main(["synth", "wheel", "--out", str(out)]) == 2  # exists, no --force
    assert main(["synth", "cone", "--points", "--out", str(tmp_path / "cone.ply")]) == 0
    assert read_shape(tmp_path / "cone.ply").is_point_cloud


@needs_perturb
def test_synth_command_remeshed(tmp_path, capsys):
    from gisif.app.cli import main

    assert main(["synth", "torus", "--remeshed", "--out", str(tmp_path / "t.obj")]) == 0
    assert "nearest-vertex" in capsys.readouterr().out
