import numpy as np
import pytest

from gisif.app.cli import main
from gisif.errors import ParameterError
from gisif.experiments.perturb import (
    decimate,
    gaussian_noise,
    mean_edge_length,
    remesh,
    sample_points,
)
from gisif.shapes.io import read_shape
from gisif.synthetic import creature

from .conftest import SYNTHETIC, needs_perturb

pytestmark = needs_perturb


@pytest.fixture(scope="module")
def body():
    return creature(2).shape


def test_noise_is_seeded_and_sized(body):
    a, back = gaussian_noise(body, 0.2, seed=4)
    b, _ = gaussian_noise(body, 0.2, seed=4)
    np.testing.assert_array_equal(a.V, b.V)
    np.testing.assert_array_equal(back, np.arange(body.n_vertices))
    step = np.linalg.norm(a.V - body.V, axis=1)
    assert np.sqrt((step**2).mean()) == pytest.approx(0.2 * mean_edge_length(body), rel=0.1)
    iso, _ = gaussian_noise(body, 0.2, seed=4, direction="isotropic")
    assert np.sqrt((np.linalg.norm(iso.V - body.V, axis=1) ** 2).mean()) == pytest.approx(
        np.sqrt(3) * 0.2 * mean_edge_length(body), rel=0.1)
    with pytest.raises(ParameterError):
        gaussian_noise(body, -1)


def test_remesh_decimate_sample_map_back_to_nearby_vertices(body):
    edge = mean_edge_length(body)
    for new, back in (remesh(body), decimate(body, 0.5), sample_points(body, 500, seed=1)):
        assert len(back) == new.n_vertices
        assert np.linalg.norm(new.V - body.V[back], axis=1).max() < 3 * edge
    assert len(decimate(body, 0.5)[0].F) <= 0.55 * len(body.F)
    with pytest.raises(ParameterError):
        decimate(body, 1.5)


def test_perturb_command(tmp_path, capsys):
    out = tmp_path / "n.off"
    assert main(["perturb", str(SYNTHETIC / "creature.off"), "--noise", "0.2", "--out", str(out)]) == 0
    assert np.load(tmp_path / "n.off.map.npz")["back"].shape == (read_shape(out).n_vertices,)
    assert main(["perturb", str(SYNTHETIC / "creature.off"), "--points", "300", "--out", str(tmp_path / "p.ply")]) == 0
    assert read_shape(tmp_path / "p.ply").is_point_cloud


@pytest.mark.slow
def test_glue_changes_the_topology_of_a_shared_shape():
    from gisif.experiments.perturb import glue

    from .conftest import shared_file

    shape = read_shape(shared_file("meshes/tosca_cat0.off"))
    from gisif.shapes.topology import euler_characteristic

    glued, back = glue(shape)
    assert euler_characteristic(glued) < 2  # genus > 0
    assert len(back) == glued.n_vertices


def test_bridge_adds_one_handle_and_moves_nothing_else(tmp_path):
    from gisif.experiments.perturb import bridge
    from gisif.shapes.topology import euler_characteristic
    from gisif.shapes.validation import validate

    shape = read_shape(SYNTHETIC / "creature.off")
    tube, back = bridge(shape)
    assert euler_characteristic(shape) - euler_characteristic(tube) == 2  # genus + 1
    assert not [f for f in validate(tube) if f.severity == "error"]
    kept = np.isin(tube.V.view([("", float)] * 3), shape.V.view([("", float)] * 3)).ravel()
    assert kept.sum() >= shape.n_vertices - 20  # only the two discs are replaced
    assert np.allclose(tube.V[kept], shape.V[back[kept]])
    assert main(["perturb", str(SYNTHETIC / "creature.off"), "--bridge", "--out", str(tmp_path / "b.off")]) == 0
    assert euler_characteristic(read_shape(tmp_path / "b.off")) == euler_characteristic(tube)
