import numpy as np
import pytest

from gisif.errors import ShapeFileError
from gisif.shapes.io import read_ply_fields, read_shape, read_symmetry, read_vts, write_mesh, write_ply, write_symmetry
from gisif.synthetic import star

from .conftest import shared_file


@pytest.fixture(scope="module")
def mesh():
    return star(1).shape


@pytest.mark.parametrize("suffix", [".off", ".obj", ".ply"])
def test_round_trip_keeps_vertex_order_exactly(tmp_path, mesh, suffix):
    path = tmp_path / f"m{suffix}"
    write_mesh(path, mesh)
    back = read_shape(path)
    np.testing.assert_array_equal(back.V, mesh.V)
    np.testing.assert_array_equal(back.F, mesh.F)
    assert back.name == "m"


def test_stl_is_welded_back_into_a_mesh(tmp_path, mesh):
    import igl

    path = tmp_path / "m.stl"
    igl.writeSTL(str(path), mesh.V, mesh.F)
    back = read_shape(path)
    assert back.n_vertices == mesh.n_vertices
    assert len(back.F) == len(mesh.F)


def test_obj_with_texture_coordinates_keeps_vertex_order(tmp_path):
    # a square split at a texture seam: 4 positions, 6 texture coordinates
    text = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvt 0.5 0\nvt 0.5 1\n" \
           "f 1/1 2/2 3/3\nf 1/5 3/6 4/4\n"
    path = tmp_path / "seam.obj"
    path.write_text(text)
    back = read_shape(path)
    assert back.n_vertices == 4
    assert back.F.tolist() == [[0, 1, 2], [0, 2, 3]]


def test_ply_fields_round_trip(tmp_path, mesh):
    from gisif.analysis.field_files import write_fields_ply

    path = tmp_path / "f.ply"
    fields = {"a": mesh.V[:, 0], "b": np.arange(3 * mesh.n_vertices, dtype=float).reshape(-1, 3)}
    write_fields_ply(path, mesh, fields)
    back = read_ply_fields(path)
    assert set(back) == {"a", "b_000", "b_001", "b_002"}
    np.testing.assert_array_equal(back["b_002"], fields["b"][:, 2])


def test_ply_without_faces_is_a_point_cloud(tmp_path, mesh):
    from gisif.shapes.shape import Shape

    path = tmp_path / "cloud.ply"
    write_ply(path, Shape(mesh.V))
    assert read_shape(path).is_point_cloud


def test_shared_faust_keeps_its_5000_ids():
    shape = read_shape(shared_file("meshes/faust_000.off"))
    ids = read_vts(shared_file("symmetry/faust_000.vts"))
    assert ids.max() < shape.n_vertices


def test_vts(tmp_path):
    path = tmp_path / "a.vts"
    path.write_text("3\n1\n2\n")
    assert read_vts(path).tolist() == [2, 0, 1]
    path.write_text("0\n")
    with pytest.raises(ShapeFileError, match="1-based"):
        read_vts(path)


def test_symmetry_sidecar_round_trip(tmp_path):
    s = star(1)
    path = tmp_path / "x.symmetry.npz"
    write_symmetry(path, s.perms, s.matrices, s.names)
    back = read_symmetry(path)
    np.testing.assert_array_equal(back["perms"], s.perms)
    assert list(back["names"]) == s.names


@pytest.mark.parametrize("name, content", [("missing.off", None), ("x.xyz2", "1 2 3"),
                                           ("empty.off", ""), ("garbage.ply", "\x00\x01binary")])
def test_unreadable_files_give_typed_errors(tmp_path, name, content):
    path = tmp_path / name
    if content is not None:
        path.write_text(content)
    with pytest.raises(ShapeFileError):
        read_shape(path)


# -- sidecars are maps of the shape they describe (issue 35, item 5) ----------------------------------------------

def _sidecar_with(tmp_path, perms):
    s = star(1)
    path = tmp_path / "s.symmetry.npz"
    write_symmetry(path, perms, s.matrices[:len(perms)], list(s.names[:len(perms)]))
    return s, path


@pytest.mark.parametrize("edit", ["a zero row", "the identity twice", "a random permutation"])
def test_a_sidecar_that_is_not_the_shapes_symmetry_group_is_refused(tmp_path, edit):
    s = star(1)
    perms = s.perms.copy()
    if edit == "a zero row":
        perms[1] = 0
    elif edit == "the identity twice":
        perms[1] = perms[0]
    else:
        perms[1] = np.random.default_rng(0).permutation(s.shape.n_vertices)
    _, path = _sidecar_with(tmp_path, perms)
    match = {"a zero row": "not a permutation", "the identity twice": "twice",
             "a random permutation": "as its matrix does"}[edit]
    with pytest.raises(ShapeFileError, match=match):
        read_symmetry(path, s.shape.n_vertices, s.shape)


def test_the_true_group_is_read_and_checked_against_the_shape(tmp_path):
    s, path = _sidecar_with(tmp_path, star(1).perms)
    assert read_symmetry(path, s.shape.n_vertices, s.shape)["perms"].shape == s.perms.shape


def test_a_truncated_binary_stl_is_called_truncated(tmp_path):
    path = tmp_path / "t.stl"
    path.write_bytes(bytes(80) + (12).to_bytes(4, "little") + bytes(200))
    with pytest.raises(ShapeFileError, match="announces 12 triangles .* truncated or damaged"):
        read_shape(path)
