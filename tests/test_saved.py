"""gisif.analysis.saved: results written and read back; ``read_analysis(check=True)`` certifies what it reads
(issue 35, item 4: nine of twenty edits were accepted before)."""

import json

import numpy as np
import pytest

import gisif
from gisif.analysis.saved import read_analysis, write_analysis
from gisif.errors import ParameterError, ShapeFileError
from gisif.npz import write_npz
from gisif.invariants.descriptors import gisifs
from gisif.invariants.embedding import sfe
from gisif.shapes.shape import Shape
from gisif.synthetic import star


@pytest.fixture(scope="module")
def result(tmp_path_factory):
    """A written analysis of the exact star (k = 30): its npz's arrays and JSON."""
    folder = tmp_path_factory.mktemp("saved")
    paths = write_analysis(gisif.analyze(star(1).shape, k=30), folder)
    with np.load(paths["npz"]) as data:
        arrays = dict(data)
    return arrays, json.loads(paths["json"].read_text())


def _consistent(arrays: dict) -> dict:
    """``arrays`` with the GISIFs, group values and SFE recomputed from its eigenvectors and groups (an edit that
    keeps every derived array consistent: only the certificate can find it)."""
    fields = gisifs(arrays["eigenvectors"], arrays["groups"])
    values = np.array([arrays["eigenvalues"][a:b].mean() for a, b in arrays["groups"]])
    return {**arrays, "gisifs": fields, "group_values": values,
            "sfe": sfe(fields, arrays["mass"], arrays["sfe_columns"])}


def _write(folder, arrays: dict, record: dict):
    npz = folder / "star.npz"
    write_npz(npz, arrays)
    (folder / "star.json").write_text(json.dumps(record))
    return npz


def _random_eigenvectors(arrays):
    rng = np.random.default_rng(3)
    Q, _ = np.linalg.qr(np.sqrt(arrays["mass"])[:, None] * rng.standard_normal(arrays["eigenvectors"].shape))
    return {**arrays, "eigenvectors": Q / np.sqrt(arrays["mass"])[:, None]}


def _scaled(arrays, factor):
    return {**arrays, "eigenvalues": arrays["eigenvalues"] * factor}


def _set_value(arrays, index, value):
    values = arrays["eigenvalues"].copy()
    values[index] = value
    return {**arrays, "eigenvalues": values}


def _swapped(arrays):
    """The closest two distinct adjacent eigenvalues swapped (on the star at k = 30, 0.07 apart: less than the
    1e-3·max|λ| that an order check with a tolerance lets through)."""
    values = arrays["eigenvalues"].copy()
    gaps = np.diff(values)
    i = int(np.argmin(np.where(gaps > 1e-6 * np.abs(values).max(), gaps, np.inf)))
    values[[i, i + 1]] = values[[i + 1, i]]
    return {**arrays, "eigenvalues": values}


def _fake_multiplicity(arrays):
    """Eigenvalues 5..7 made one value, and their groups one group of three."""
    values = arrays["eigenvalues"].copy()
    values[5:8] = values[5]
    cuts = sorted({0, 5, 8, len(values)} | {int(b) for a, b in arrays["groups"] if b < 5 or b > 8})
    groups = np.array(list(zip(cuts[:-1], cuts[1:])), dtype=np.int64)
    return {**arrays, "eigenvalues": values, "groups": groups,
            "sfe_columns": np.arange(1, min(len(groups), 1 + len(arrays["sfe_columns"])))}


def _moved(arrays):
    V = arrays["vertices"].copy()
    V[:, 2] *= 1.3
    return {**arrays, "vertices": V}


#: Edits that keep every derived array consistent, so that only the certificate (operator, residuals, inertia) finds
#: them; each is refused.
CONSISTENT_EDITS = {
    "vertices moved": _moved,
    "random S-orthonormal eigenvectors": _random_eigenvectors,
    "eigenvalues x10": lambda a: _scaled(a, 10.0),
    "an eigenvalue of -5": lambda a: _set_value(a, 0, -5.0),
    "adjacent eigenvalues swapped": _swapped,
    "a fake multiplicity of 3": _fake_multiplicity,
}


@pytest.mark.parametrize("edit", CONSISTENT_EDITS)
def test_an_edit_that_keeps_the_derived_arrays_consistent_is_refused(tmp_path, result, edit):
    arrays, record = result
    npz = _write(tmp_path, _consistent(CONSISTENT_EDITS[edit](arrays)), record)
    with pytest.raises(ShapeFileError, match="not a gisif result"):
        read_analysis(npz)


def test_check_false_reads_what_the_certificate_refuses(tmp_path, result):
    arrays, record = result
    npz = _write(tmp_path, _consistent(_moved(arrays)), record)
    assert read_analysis(npz, check=False).shape.n_vertices == len(arrays["vertices"])


def test_an_unedited_result_is_certified_in_double_and_single_precision(tmp_path):
    analysis = gisif.analyze(star(1).shape, k=24)
    for float32 in (False, True):
        folder = tmp_path / str(float32)
        paths = write_analysis(analysis, folder, float32=float32)
        assert read_analysis(paths["npz"]).spectrum.k == 24


def _json_edit(record, **parameters):
    return {**record, "parameters": {**record["parameters"], **parameters}}


def test_a_next_eigenvalue_that_is_not_a_number_is_refused(tmp_path, result):
    arrays, record = result
    record = {**_json_edit(record), "parameters": {**record["parameters"]}}
    text = json.dumps(_json_edit(record, next_eigenvalue=0.0)).replace('"next_eigenvalue": 0.0',
                                                                        '"next_eigenvalue": NaN')
    npz = _write(tmp_path, arrays, {})
    (tmp_path / "star.json").write_text(text)
    with pytest.raises(ShapeFileError, match="next_eigenvalue"):
        read_analysis(npz)


def test_float_faces_are_refused(tmp_path, result):
    arrays, record = result
    npz = _write(tmp_path, {**arrays, "faces": arrays["faces"].astype(np.float64)}, record)
    with pytest.raises(ShapeFileError, match="faces are not integers"):
        read_analysis(npz)


def test_reversed_group_values_are_refused(tmp_path, result):
    arrays, record = result
    npz = _write(tmp_path, {**arrays, "group_values": arrays["group_values"][::-1]}, record)
    with pytest.raises(ShapeFileError, match="group_values"):
        read_analysis(npz)


def test_a_json_group_table_of_other_groups_is_refused(tmp_path, result):
    arrays, record = result
    table = [{**row, "stop": row["stop"] + 1} for row in record["groups"]]
    npz = _write(tmp_path, arrays, {**record, "groups": table})
    with pytest.raises(ShapeFileError, match="group table"):
        read_analysis(npz)


# -- names from data never become paths (issue 35, item 3) -------------------------------------------------------

@pytest.mark.parametrize("name", ["../../escape", "sub/name", "..", ".", "", "a\0b"])
def test_a_shape_name_that_is_not_a_file_stem_is_refused_where_the_shape_is_made(name):
    with pytest.raises(ParameterError, match="name"):
        Shape(star(1).shape.V, star(1).shape.F, name)


def test_a_shape_name_must_be_a_string():
    with pytest.raises(ParameterError, match="must be a string"):
        Shape(star(1).shape.V, star(1).shape.F, 5)


def test_write_analysis_writes_only_inside_its_folder(tmp_path):
    analysis = gisif.analyze(star(1).shape, k=12)
    object.__setattr__(analysis.shape, "name", "../../escape")  # forced past the check where a Shape is made
    with pytest.raises(ParameterError, match="not a file stem"):
        write_analysis(analysis, tmp_path / "a" / "b")
    assert not list(tmp_path.rglob("escape*"))


def test_from_trimesh_takes_no_path_from_the_metadata():
    trimesh = pytest.importorskip("trimesh")
    mesh = trimesh.creation.icosphere(1)
    mesh.metadata["name"] = "../../escape"
    assert gisif.from_trimesh(mesh).name == "shape"
    mesh.metadata["file_path"] = "/data/scans/cat0.off"
    assert gisif.from_trimesh(mesh).name == "cat0"
