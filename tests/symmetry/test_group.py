"""gisif.symmetry.group: every intrinsic symmetry as a map, the group table and its name."""

import numpy as np
import pytest

import gisif
from gisif.analysis.pipeline import analyze
from gisif.errors import ParameterError
from gisif.experiments.evaluate import symmetry_scores
from gisif.symmetry.group.names import element_orders, is_group_table, point_group_name
from gisif.symmetry.group.table import composition_distances, consistent_elements, generated
from gisif.symmetry.inputs import SymmetryContext
from gisif.symmetry.maps.measures import DiffusionProbe
from gisif.symmetry.params import SymmetryParams
from gisif.synthetic import cone, creature, octopus, ribbed_cone, rounded_box, star, torus, wheel
from gisif.synthetic.point_groups import close_group, rotation_z
from gisif.synthetic.point_groups import reflection as mirror


def _table(matrices):
    key = {tuple(np.round(M, 6).ravel() + 0.0): i for i, M in enumerate(matrices)}
    return np.array([[key[tuple(np.round(A @ B, 6).ravel() + 0.0)] for B in matrices] for A in matrices])


def _corrupted(shape, T, fraction, seed):
    """``T`` with a seeded ``fraction`` of its images moved to a mesh neighbour of the image."""
    rng = np.random.default_rng(seed)
    F = shape.F
    neighbour = np.empty(shape.n_vertices, dtype=np.int64)
    neighbour[F[:, 0]], neighbour[F[:, 1]], neighbour[F[:, 2]] = F[:, 1], F[:, 2], F[:, 0]
    moved = rng.random(len(T)) < fraction
    out = T.copy()
    out[moved] = neighbour[T[moved]]
    return out


@pytest.mark.parametrize("generators, fixed_rule, name", [
    ([rotation_z(2 * np.pi / 5), mirror([0, 1, 0]), mirror([0, 0, 1])], None, "D5h"),
    ([rotation_z(2 * np.pi / 8), mirror([0, 1, 0])], None, "C8v"),
    ([rotation_z(2 * np.pi / 4), mirror([0, 0, 1])], None, "C4h"),
    ([rotation_z(2 * np.pi / 3)], None, "C3"),
    ([-np.eye(3)], "inversion", "Ci"),
    ([mirror([1, 0, 0]), mirror([0, 1, 0]), mirror([0, 0, 1])], "inversion", "D2h"),
    ([rotation_z(np.pi / 2) @ mirror([0, 0, 1]), mirror([1, 1, 0])], None, "D2d"),
    ([rotation_z(np.pi / 2) @ mirror([0, 0, 1])], None, "S4"),
])
def test_point_group_names_of_matrix_groups(generators, fixed_rule, name):
    G = close_group(generators)
    reverses = np.linalg.det(G) < 0
    has_fixed = np.array([not np.allclose(M, -np.eye(3)) for M in G])  # only the inversion fixes no surface point
    table = _table(G)
    assert is_group_table(table)
    assert point_group_name(table, reverses, has_fixed) == name


def test_non_group_table_is_unknown():
    table = np.array([[0, 1, 2], [1, 0, 2], [2, 2, 0]])
    assert not is_group_table(table)
    assert point_group_name(table, np.zeros(3, bool), np.ones(3, bool)) == "unknown"
    assert element_orders(np.array([[0, 1], [1, 0]])).tolist() == [1, 2]


@pytest.mark.parametrize("make, name", [
    (lambda: star(2), "D5h"), (lambda: wheel(1, spokes=4), "D4h"), (lambda: octopus(1), "C8v"),
    (lambda: creature(1), "Cs"), (lambda: torus(2), "D16h"), (lambda: rounded_box(2), "D2h"), (lambda: cone(1), "C16v"),
    (lambda: ribbed_cone(2), "C3v"),
])
def test_exact_shapes_give_their_whole_group(make, name):
    s = make()
    a = analyze(s.shape, k=60)
    stages = []
    found = gisif.symmetries(a.symmetry_input(), context=SymmetryContext(progress=stages.append))
    assert not any("mirror" in stage for stage in stages)  # exact: the anchors' maps suffice, no mirror step
    scores = symmetry_scores(found, s.perms, s.shape.V, a.spectrum.area)
    assert found.order == s.order and scores["recovered"] == s.order
    assert min(scores["exact_fraction"]) >= 0.99
    assert scores["table_correct"] and found.name == name
    truth_reverses = np.linalg.det(s.matrices) < 0
    match = [int(np.argmax((found.maps == P).mean(axis=1))) for P in s.perms]
    assert np.array_equal(found.reverses[match], truth_reverses)
    assert np.array_equal(found.orders[match], element_orders(found.table)[match])
    assert found.residual.max() < 1e-8 and found.confidence.min() > 0.99
    # functional maps are block orthogonal and carry the eigenfunctions
    K = found.functional_maps.shape[1]
    Phi = a.spectrum.eigenvectors[:, :K]
    for T, C in zip(found.maps, found.functional_maps):
        assert np.allclose(C @ C.T, np.eye(K), atol=1e-8)
        assert np.allclose(Phi[T], Phi @ C, atol=1e-6)


def test_fixed_points_and_identity_first():
    s = creature(1)
    found = gisif.symmetries(analyze(s.shape, k=40).symmetry_input())
    assert np.array_equal(found.maps[0], np.arange(s.shape.n_vertices))
    assert found.fixed_points[0] == s.shape.n_vertices
    on_plane = int((np.abs(s.shape.V[:, 0]) < 1e-9).sum()) if (s.perms[1] != np.arange(s.shape.n_vertices)).any() else 0
    assert 0 < found.fixed_points[1] <= max(on_plane, 1) * 3
    arrays = found.as_arrays()
    expected = {"maps", "functional_maps", "orders", "reverses", "fixed_points", "confidence", "table", "name"}
    assert expected <= set(arrays)


def test_max_order_and_errors():
    s = star(2)
    a = analyze(s.shape, k=40)
    assert gisif.symmetries(a.symmetry_input(), SymmetryParams(max_order=4)).order == 4
    with pytest.raises(ParameterError, match="max_order"):
        SymmetryParams(max_order=0)
    cloud = analyze(gisif.Shape(s.shape.V, None, "cloud"), k=20)
    with pytest.raises(ParameterError, match="point cloud"):
        gisif.symmetries(cloud.symmetry_input())


def test_seed_makes_it_reproducible():
    s = octopus(1)
    a = analyze(s.shape, k=40)
    one, two = a.symmetries(SymmetryParams(seed=3)), a.symmetries(SymmetryParams(seed=3))
    assert np.array_equal(one.maps, two.maps) and np.array_equal(one.table, two.table)


def test_polish_repairs_a_degraded_mirror_and_keeps_an_exact_one():
    from gisif.symmetry.group.pipeline import polish
    from gisif.symmetry.group.search import Element, GroupSearch

    s = creature(2)
    x = analyze(s.shape, k=60).symmetry_input(60)
    params = SymmetryParams(refine_k=60)
    bad = _corrupted(s.shape, s.perms[1], 0.1, seed=1)
    search = GroupSearch(x, params.group)
    residual = search.residual(bad)
    search.elements.append(Element(bad, np.eye(x.basis), residual, "anchor"))
    polish(search, params.mirror, SymmetryContext())
    polished = search.elements[1]
    assert polished.origin == "polished" and polished.residual < residual
    assert np.mean(polished.map == s.perms[1]) > np.mean(bad == s.perms[1]) + 0.05
    exact = GroupSearch(x, params.group)  # an exact element (residual at rounding error) is not touched
    exact.elements.append(Element(s.perms[1], np.eye(x.basis), 1e-14, "anchor"))
    polish(exact, params.mirror, SymmetryContext())
    assert exact.elements[1].origin == "anchor"


def test_refine_k_is_checked():
    with pytest.raises(ParameterError, match="refine_k"):
        SymmetryParams(refine_k=4)


def test_faust_mirror_element_is_as_good_as_gisif_mirror():
    from gisif.experiments.evaluate import mirror_hit_rates
    from gisif.shapes.geodesics import GeodesicDistances
    from gisif.shapes.io import read_shape, read_vts

    from ..conftest import shared_file

    path = shared_file("meshes/faust_000.off")
    pairs = [read_vts(shared_file(f"symmetry/faust_000{suffix}")) for suffix in (".vts", ".sym.vts")]
    a = analyze(read_shape(path), k=100, eps="auto", select="auto")
    found = a.symmetries()
    assert found.order == 2 and found.name == "Cs" and found.reverses.tolist() == [False, True]
    rates = mirror_hit_rates({"group": found.maps[1], "mirror": a.mirror()[1]}, *pairs,
                             GeodesicDistances(a.shape), a.spectrum.area)
    assert rates["group"] >= rates["mirror"] - 0.01 and rates["group"] > 0.9


@pytest.mark.slow
def test_tosca_dog1_is_bilateral_with_no_third_map():
    """Before issue 28 a wrong, orientation-preserving third map passed the residual bar on dog1 (0.299) and the
    group check dropped it; whichever way the search goes, the group that comes out is Cs, checked."""
    from gisif.shapes.io import read_shape

    from ..conftest import shared_file

    a = analyze(read_shape(shared_file("meshes/tosca_dog1.off")), k=100, eps="auto", select="auto")
    found = a.symmetries()
    assert found.order == 2 and found.name == "Cs" and found.reverses.tolist() == [False, True]
    assert found.params["group_checked"]


@pytest.mark.slow
def test_a_finer_exact_star_keeps_its_whole_group():
    """At 3602 vertices the sample's fit leaves candidates a vertex spacing off the exact maps; once an exact
    element sets the rounding-error bar they are polished on every vertex (``GroupSearch.polished``): C2v
    (4 of 20) without it."""
    s = star(4)
    found = gisif.symmetries(analyze(s.shape, k=100, solve_k=200).symmetry_input())
    assert found.order == 20 and found.name == "D5h"
    matched = [np.mean(found.maps == perm, axis=1).max() for perm in s.perms]
    assert min(matched) == 1.0  # every true element vertex-exact


def test_a_map_no_group_table_holds_is_dropped_and_a_partial_group_shrinks_to_a_subgroup():
    s = star(2)
    a = gisif.analyze(s.shape, k=40)
    probe = DiffusionProbe(a.spectrum)
    perms = np.array(s.perms)
    reverses = np.linalg.det(s.matrices) < 0
    assert np.array_equal(perms[0], np.arange(s.shape.n_vertices))
    wrong = np.random.default_rng(1).permutation(s.shape.n_vertices)  # a map that is no symmetry
    distances = composition_distances(probe, np.vstack([perms, wrong]))
    for trust in (0.2, 1.0):  # also when the wrong map looks more confident than the true ones (0.9)
        keep = consistent_elements(distances, np.append(reverses, False),
                                   np.append(np.r_[1.0, np.full(len(perms) - 1, 0.9)], trust))
        assert keep.tolist() == list(range(len(perms)))
    missing = np.delete(perms, 1, axis=0)  # one rotation lost: 19 maps are no group
    kept = consistent_elements(composition_distances(probe, missing), np.delete(reverses, 1), np.ones(len(missing)))
    subgroup = missing[kept]
    products = {tuple(A[B]) for A in subgroup for B in subgroup}
    # D5h's largest subgroups without a 5-fold rotation have order 4 (C2v)
    assert products == {tuple(T) for T in subgroup} and len(kept) == 4
    # C5's other powers are missing
    assert generated(composition_distances(probe, perms[:3]), np.array([0, 1]), 0.5) is None
