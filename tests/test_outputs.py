"""Outputs people open: the PLY in MeshLab (quality, colours), the VTU in ParaView (meshio), smaller npz, provenance."""

import hashlib
import json

import numpy as np
import pytest

from gisif.analysis.saved import read_analysis, write_analysis
from gisif.app.cli import main
from gisif.shapes.io import read_ply_fields, read_shape

from .conftest import SYNTHETIC, needs_perturb


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    """``gisif analyze`` of the star with both mesh formats."""
    out = tmp_path_factory.mktemp("analyze")
    assert main(["analyze", str(SYNTHETIC / "star.off"), "--k", "30", "--format", "ply", "--format", "vtu",
                 "--out", str(out), "--quiet"]) == 0
    return out


@needs_perturb
def test_meshlab_importer_sees_quality_and_colours(written):
    import pymeshlab

    meshes = pymeshlab.MeshSet()
    meshes.load_new_mesh(str(written / "star.ply"))
    mesh = meshes.current_mesh()
    gisif_1 = read_ply_fields(written / "star.ply")["gisif_001"]
    np.testing.assert_allclose(mesh.vertex_scalar_array(), gisif_1, rtol=1e-6, atol=1e-7)  # quality is float32
    colours = mesh.vertex_color_matrix()[:, :3]
    assert mesh.has_vertex_color() and len(np.unique(colours, axis=0)) > 10


def test_ply_keeps_every_named_field_beside_quality(written):
    fields = read_ply_fields(written / "star.ply")
    data = np.load(written / "star.npz")
    assert {"quality", "red", "green", "blue"} <= set(fields)
    assert sum(name.startswith("gisif_") for name in fields) == data["gisifs"].shape[1]
    assert sum(name.startswith("sfe_") for name in fields) == data["sfe"].shape[1]


def test_meshio_reads_the_vtu_with_one_array_per_field_kind(written):
    import meshio

    vtu = meshio.read(written / "star.vtu")
    data = np.load(written / "star.npz")
    np.testing.assert_array_equal(vtu.points, read_shape(SYNTHETIC / "star.off").V)
    assert vtu.cells_dict["triangle"].shape == (3960, 3)
    assert sorted(vtu.point_data) == ["gisif", "sfe"]
    for name, array in (("gisif", data["gisifs"]), ("sfe", data["sfe"])):
        field = vtu.point_data[name]
        assert field.shape == array.shape and field.dtype == np.float32  # mesh files are for viewing (MESH_FLOAT32)
        np.testing.assert_allclose(field, array, rtol=1e-6, atol=1e-6 * np.abs(array).max())


def test_paraview_sees_each_kind_as_one_array_of_components(written):
    """What ParaView's reader goes by: each DataArray's name and NumberOfComponents in the XML."""
    import xml.etree.ElementTree as ET

    data = np.load(written / "star.npz")
    arrays = {a.get("Name"): a.get("NumberOfComponents")
              for a in ET.parse(written / "star.vtu").getroot().iter("DataArray") if a.get("Name") in ("gisif", "sfe")}
    assert arrays == {"gisif": str(data["gisifs"].shape[1]), "sfe": str(data["sfe"].shape[1])}


def test_json_records_the_input_hash_and_versions(written):
    summary = json.loads((written / "star.json").read_text())
    assert summary["input_sha256"] == hashlib.sha256((SYNTHETIC / "star.off").read_bytes()).hexdigest()
    assert set(summary["versions"]) == {"gisif", "numpy", "scipy", "libigl", "cholespy", "qdldl"}
    assert summary["versions"]["numpy"] == np.__version__


def test_float32_and_compressed_npz_are_smaller_and_read_back(star_analysis, tmp_path):
    full = write_analysis(star_analysis, tmp_path / "full")
    small = write_analysis(star_analysis, tmp_path / "small", float32=True, compressed=True)
    assert small["npz"].stat().st_size < 0.6 * full["npz"].stat().st_size
    assert small["ply"].stat().st_size == full["ply"].stat().st_size  # mesh fields are single precision anyway
    back = read_analysis(small["npz"], star_analysis.shape)
    assert back.gisifs.dtype == np.float64
    np.testing.assert_allclose(back.gisifs, star_analysis.gisifs, rtol=1e-6, atol=1e-6)
    np.testing.assert_array_equal(back.spectrum.eigenvalues, star_analysis.spectrum.eigenvalues)


def test_point_cloud_vtu_has_vertex_cells(tmp_path):
    import meshio

    from gisif.analysis.field_files import write_fields_vtu

    cloud = read_shape(SYNTHETIC / "sphere.off", as_points=True)
    write_fields_vtu(tmp_path / "c.vtu", cloud, {"z": cloud.V[:, 2]}, float32=True)
    vtu = meshio.read(tmp_path / "c.vtu")
    assert vtu.cells_dict["vertex"].shape == (cloud.n_vertices, 1) and vtu.point_data["z"].dtype == np.float32


def test_segment_ply_shows_the_labels_as_quality(tmp_path):
    assert main(["segment", str(SYNTHETIC / "star.off"), "--clusters", "4", "--k", "30", "--out", str(tmp_path),
                 "--quiet"]) == 0
    fields = read_ply_fields(tmp_path / "star.segments.ply")
    np.testing.assert_array_equal(fields["quality"], fields["label"])
