"""Bad input: every defect is found, named with ids, and ends in a typed error or a documented fix."""

import hashlib

import numpy as np
import pytest

from gisif.analysis.pipeline import analyze, prepare
from gisif.app.cli import main
from gisif.errors import (
    GisifError,
    GisifWarning,
    InvalidShapeError,
    ResourceError,
    ShapeFileError,
    SolverError,
)
from gisif.shapes.io import read_shape, write_mesh
from gisif.shapes.repair import repair
from gisif.shapes.shape import Shape
from gisif.shapes.validation import check_analyzable, validate
from gisif.synthetic import sphere

from .conftest import needs_perturb, shared_file


@pytest.fixture(scope="module")
def ball():
    return sphere(2).shape  # 162 vertices, closed


def codes(shape, k=None):
    return {f.code: f for f in validate(shape, k)}


def with_faces(shape, F):
    return Shape(shape.V, F, "broken")


def test_clean_mesh_has_no_findings(ball):
    assert validate(ball, k=100) == []


def test_non_manifold_edge(ball):
    a, b = ball.F[0, :2]
    V = np.vstack([ball.V, [[5.0, 5, 5]]])
    F = np.vstack([ball.F, [[a, b, len(ball.V)]]])
    found = codes(Shape(V, F))
    assert found["non_manifold_edge"].count == 1
    assert f"{min(a, b)}-{max(a, b)}" in found["non_manifold_edge"].message


def test_pinch_vertex(ball):
    # a second ball touching the first at one vertex
    other = ball.V + (ball.V[0] - (-ball.V[0]))
    V = np.vstack([ball.V, np.delete(other, 0, axis=0)])  # reuse vertex 0 as the touching point
    # vertex 0 of the copy is the mirror point -V0 moved onto V0; map copy ids accordingly
    touching = int(np.argmin(np.linalg.norm(ball.V + ball.V[0], axis=1)))
    ids = np.arange(len(ball.V))
    mapped = np.where(ids < touching, ids + len(ball.V), np.where(ids > touching, ids + len(ball.V) - 1, 0))
    F = np.vstack([ball.F, mapped[ball.F]])
    found = codes(Shape(V, F))
    assert found["non_manifold_vertex"].ids == (0,)


def test_degenerate_and_duplicate_faces(ball):
    F = np.vstack([ball.F, ball.F[:2], [[0, 0, 1]]])
    found = codes(with_faces(ball, F))
    assert found["duplicate_face"].count == 2
    assert found["degenerate_face"].ids == (len(ball.F) + 2,)


def test_zero_area_face_with_distinct_corners():
    V = np.array([[0.0, 0, 0], [1, 0, 0], [2, 0, 0], [0, 1, 0]])
    found = codes(Shape(V, np.array([[0, 1, 2], [0, 1, 3]])))
    assert found["degenerate_face"].ids == (0,)


def test_duplicate_and_unreferenced_vertices(ball):
    V = np.vstack([ball.V, ball.V[:3]])
    found = codes(Shape(V, ball.F))
    assert found["duplicate_vertex"].severity == "warning"
    assert found["unreferenced_vertex"].ids == tuple(range(len(ball.V), len(ball.V) + 3))


def test_nan_coordinates_are_refused_on_construction(ball):
    V = ball.V.copy()
    V[7] = np.nan
    with pytest.raises(InvalidShapeError, match="NaN.*7"):
        Shape(V, ball.F)


def test_inconsistent_orientation_is_a_warning(ball):
    F = ball.F.copy()
    F[5] = F[5, ::-1]
    found = codes(with_faces(ball, F))
    assert found["inconsistent_orientation"].severity == "warning"
    analyze(with_faces(ball, F), k=10, m=3)  # the Laplacian does not depend on orientation


def test_components_are_an_error_and_the_policy_splits_them(ball):
    two = Shape(np.vstack([ball.V, ball.V + 3]), np.vstack([ball.F, ball.F + len(ball.V)]), "two")
    assert codes(two)["components"].count == 2
    with pytest.raises(InvalidShapeError, match="components="):
        analyze(two, k=10)
    shapes, notes, _ = prepare(two, k=10, components="largest")
    assert len(shapes) == 1 and "largest" in notes[0]
    a = analyze(shapes[0], k=10, m=3)
    assert (a.spectrum.eigenvalues < 1e-8).sum() == 1  # one zero eigenvalue, not two
    shapes, _, _ = prepare(two, k=10, components="all")
    np.testing.assert_array_equal(shapes[1].source_ids, np.arange(len(ball.V), 2 * len(ball.V)))


def test_boundary_is_allowed_and_reported(ball):
    open_ball = with_faces(ball, ball.F[1:])
    with pytest.warns(GisifWarning, match="boundary edges"):
        a = analyze(open_ball, k=10, m=3)
    assert any("boundary edges" in w for w in a.warnings)


def test_too_few_vertices(ball):
    with pytest.raises(InvalidShapeError, match="pass k <= "):
        check_analyzable(ball, k=500)


def test_shared_non_manifold_edge_mesh():
    shape = read_shape(shared_file("broken/suzanne_nonmanifold_edge.obj"))
    found = codes(shape)
    assert {"non_manifold_edge", "duplicate_face", "components", "boundary"} <= set(found)


def test_shared_pinch_vertex_mesh():
    shape = read_shape(shared_file("broken/cow_pinched_vertex.obj"))
    assert codes(shape)["non_manifold_vertex"].ids == (253,)


@needs_perturb
@pytest.mark.parametrize("name", ["suzanne_nonmanifold_edge.obj", "cow_pinched_vertex.obj"])
def test_repair_makes_shared_broken_meshes_analyzable(tmp_path, capsys, name):
    path = shared_file(f"broken/{name}")
    digest = hashlib.sha256(path.read_bytes()).hexdigest()
    assert main(["analyze", str(path), "--k", "20", "--out", str(tmp_path)]) == 2
    assert main(["analyze", str(path), "--k", "20", "--repair", "--out", str(tmp_path)]) == 0
    err = capsys.readouterr().err
    assert "repair:" in err
    stem = path.stem
    data = np.load(tmp_path / f"{stem}.npz")
    original = read_shape(path)
    fixed = read_shape(tmp_path / f"{stem}.ply")
    np.testing.assert_array_equal(fixed.V, original.V[data["source_vertex_ids"]])
    assert hashlib.sha256(path.read_bytes()).hexdigest() == digest  # the input is untouched


@needs_perturb
def test_repair_command_reports_changes(tmp_path, capsys):
    import json

    path = shared_file("broken/cow_pinched_vertex.obj")
    out = tmp_path / "cow.off"
    assert main(["repair", str(path), "--out", str(out)]) == 0
    assert "split non-manifold vertices" in capsys.readouterr().out
    report = json.loads((tmp_path / "cow.off.repair.json").read_text())
    assert report["before"]["non_manifold_vertex"] == 1
    assert "non_manifold_vertex" not in report["after"]
    assert len(report["source_vertex_ids"]) == read_shape(out).n_vertices


@needs_perturb
def test_repair_fixes_generated_defects(ball):
    V = np.vstack([ball.V, ball.V[:1] * 3])  # one unreferenced vertex
    F = np.vstack([ball.F, ball.F[:1], [[0, 0, 1]]])  # duplicate and degenerate faces
    fixed, report = repair(Shape(V, F))
    assert report["after"] == {}
    assert fixed.n_vertices == len(ball.V)
    np.testing.assert_array_equal(fixed.V, V[fixed.source_ids])


# -- files ---------------------------------------------------------------------------------------


def valid_text(shape, suffix, tmp_path):
    path = tmp_path / f"valid{suffix}"
    write_mesh(path, shape)
    return path.read_bytes()


@pytest.fixture(scope="module")
def small_files(tmp_path_factory):
    folder = tmp_path_factory.mktemp("valid")
    return {suffix: valid_text(sphere(1).shape, suffix, folder) for suffix in (".off", ".obj", ".ply")}


@pytest.mark.parametrize("suffix", [".off", ".obj", ".ply"])
def test_truncated_files(tmp_path, ball, suffix):
    data = valid_text(ball, suffix, tmp_path)
    path = tmp_path / f"cut{suffix}"
    path.write_bytes(data[: len(data) // 2])
    with pytest.raises((ShapeFileError, InvalidShapeError)):
        read_shape(path)


@pytest.mark.parametrize("name, content", [
    ("empty.obj", b""),
    ("empty.stl", b""),
    ("wrong.off", b"v 0 0 0\nv 1 0 0\nf 1 2 3\n"),
    ("garbage.stl", bytes(range(256)) * 3),
    ("garbage.obj", b"\x89PNG\r\n\x1a\n\x00\x00"),
    ("huge.off", b"OFF\n1000000000000 1000000000000 0\n0 0 0\n"),
    ("huge.ply", b"ply\nformat binary_little_endian 1.0\nelement vertex 1000000000000\nproperty float x\n"
                 b"property float y\nproperty float z\nend_header\n"),
    ("huge.stl", b"\x00" * 80 + (4_000_000_000).to_bytes(4, "little") + b"\x00" * 100),
])
def test_bad_files_give_typed_errors_before_allocating(tmp_path, name, content):
    path = tmp_path / name
    path.write_bytes(content)
    with pytest.raises(ShapeFileError):
        read_shape(path)


def test_memory_estimate_refuses_before_solving(monkeypatch, ball, capsys, tmp_path):
    import gisif.spectral.spectrum

    monkeypatch.setattr(gisif.spectral.spectrum, "available_memory_bytes", lambda: 1000)
    with pytest.raises(ResourceError, match="GiB.*pass a smaller k"):
        analyze(sphere(3).shape, k=10)
    path = tmp_path / "s.off"
    write_mesh(path, sphere(3).shape)
    assert main(["analyze", str(path), "--k", "10", "--no-cache", "--out", str(tmp_path / "o")]) == 2
    assert "GiB" in capsys.readouterr().err


def test_solver_nan_is_reported(monkeypatch):
    import gisif.spectral.spectrum

    def broken(solve, L, mass, k, sigma, method):
        return np.full(k, np.nan), np.full((L.shape[0], k), np.nan), method

    monkeypatch.setattr(gisif.spectral.spectrum, "shift_invert_eigenpairs", broken)
    with pytest.raises(SolverError, match="NaN"):
        analyze(sphere(3).shape, k=10)


def test_interrupted_write_leaves_no_file(monkeypatch, tmp_path):
    import gisif.analysis.saved

    a = analyze(sphere(2).shape, k=10, m=3)

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(gisif.analysis.saved, "write_fields_ply", interrupted)
    with pytest.raises(KeyboardInterrupt):
        gisif.analysis.saved.write_analysis(a, tmp_path)
    assert list(tmp_path.iterdir()) == []


# -- fuzzing: every case ends in a result or a typed error ---------------------------------------

from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

FUZZ = settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])


def outcome(shape_or_path, tmp_path):
    """Analyze; return the Analysis or the typed error. Any other exception fails the test."""
    try:
        shape = read_shape(shape_or_path) if not isinstance(shape_or_path, Shape) else shape_or_path
        shapes, _, _ = prepare(shape, k=4)
        results = [analyze(s, k=4, m=2) for s in shapes]
    except GisifError as exc:
        return exc
    for a in results:
        assert np.isfinite(a.spectrum.eigenvalues).all() and np.isfinite(a.gisifs).all()
        assert np.isfinite(a.sfe).all()
    return results


@FUZZ
@given(n=st.integers(1, 25), m=st.integers(0, 40), seed=st.integers(0, 2**31))
def test_fuzz_random_meshes(tmp_path, n, m, seed):
    rng = np.random.default_rng(seed)
    V = rng.normal(size=(n, 3)).round(rng.integers(0, 3))  # rounding makes duplicates and degeneracies
    F = rng.integers(0, n, size=(m, 3)) if m else None
    try:
        shape = Shape(V, F)
    except InvalidShapeError:
        return
    outcome(shape, tmp_path)


@FUZZ
@given(data=st.binary(max_size=400), suffix=st.sampled_from([".off", ".obj", ".ply", ".stl"]))
def test_fuzz_random_bytes(tmp_path, data, suffix):
    path = tmp_path / f"fuzz{suffix}"
    path.write_bytes(data)
    outcome(path, tmp_path)


@FUZZ
@given(suffix=st.sampled_from([".off", ".obj", ".ply"]), cut=st.integers(0, 10**6), length=st.integers(0, 40),
       insert=st.binary(max_size=12))
def test_fuzz_edited_valid_files(tmp_path, small_files, suffix, cut, length, insert):
    data = small_files[suffix]
    cut %= len(data)
    path = tmp_path / f"edited{suffix}"
    path.write_bytes(data[:cut] + insert + data[cut + length:])
    outcome(path, tmp_path)


def test_a_shape_validated_again_is_not_recomputed_unless_its_arrays_changed(monkeypatch):
    """``prepare`` and then ``analyze`` validate the same shape: the second time costs a hash, and a change made
    through a view of the caller's array that stayed writable is still found."""
    import gisif.shapes.validation as validation

    base = sphere(2).shape
    V = base.V.copy()
    writable = V[:]  # a view made before the Shape took (and froze) the caller's array
    shape = Shape(V, base.F, "s")
    assert shape.V is V and not V.flags.writeable and writable.flags.writeable
    computed = []
    full = validation._findings
    monkeypatch.setattr(validation, "_findings", lambda s: computed.append(s) or full(s))
    assert validate(shape) == [] and validate(shape, k=10) == [] and len(computed) == 1
    writable[base.F[0, 1]] = writable[base.F[0, 0]]  # two corners of face 0 now coincide
    codes = {f.code for f in validate(shape)}
    assert len(computed) == 2 and {"degenerate_face", "duplicate_vertex"} <= codes
