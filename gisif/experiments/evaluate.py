"""Scores against ground truth: invariance of GISIFs under known symmetries."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ..invariants.groups import ranges
from ..shapes.geodesics import GeodesicDistances
from ..symmetry.inputs import SymmetryContext
from ..symmetry.params import SMOOTHING, SymmetryParams
from ..symmetry.maps.measures import GeodesicDistortion
from ..symmetry.mirror import accepted_mirror
from ..symmetry.applications.orbits import orbit_of
from ..symmetry.applications.segmentation import segment_analysis

#: Seeded source vertices of the ``mirror_distortion`` score.
DISTORTION_SOURCES = 200
#: Pairs whose partners lie closer than this fraction of √area (on or near the symmetry plane) are not scored.
PAIR_SEPARATION = 0.2
#: A mapped or detected point counts when it lies within this fraction of √area (geodesic) of the truth.
HIT_RADIUS = 0.05


def invariance_errors(fields: np.ndarray, mass: np.ndarray, maps: np.ndarray) -> np.ndarray:
    """Relative L²(S) error ``‖f − f∘T‖ / ‖f‖`` of each field under each symmetry map.

    Parameters
    ----------
    fields : (n, g) GISIFs
    mass : (n,) lumped mass
    maps : (|G|, n) int
        ``maps[t, i]`` is the vertex that symmetry ``t`` sends vertex ``i`` to.

    Returns
    -------
    (|G|, g) float array

    Examples
    --------
    >>> f = np.array([[1.0], [2.0], [1.0]])
    >>> invariance_errors(f, np.ones(3), np.array([[0, 1, 2], [2, 1, 0]])).ravel().tolist()
    [0.0, 0.0]
    """
    norms = np.sqrt(mass @ fields**2)
    return np.array([np.sqrt(mass @ (fields - fields[T]) ** 2) / norms for T in maps])


def pair_maps(a: np.ndarray, b: np.ndarray, n: int) -> np.ndarray:
    """The symmetry given as pairs ``a[i] ↔ b[i]`` (``.vts`` files) as a (1, n) vertex map.

    Vertices not listed map to themselves; pairs are used both ways.
    """
    T = np.arange(n)
    T[a] = b
    T[b] = a
    return T[None, :]


def directed_pair_map(a: np.ndarray, b: np.ndarray, n: int) -> np.ndarray:
    """The vertex map ``a[i] → b[i]`` of ``.vts`` pairs (the last pair wins for a repeated source); the
    other vertices stay in place.

    Examples
    --------
    >>> directed_pair_map(np.array([0, 1]), np.array([3, 2]), 4).tolist()
    [3, 2, 2, 3]
    """
    T = np.arange(n)
    T[a] = b
    return T


def listed_vertices(a: np.ndarray, b: np.ndarray, n: int) -> np.ndarray:
    """(n,) bool mask of the vertices that pairs ``a[i] ↔ b[i]`` give a partner (``pair_maps`` keeps the rest
    in place, which would count as symmetric).

    Examples
    --------
    >>> listed_vertices(np.array([0]), np.array([3]), 5).tolist()
    [True, False, False, True, False]
    """
    known = np.zeros(n, dtype=bool)
    known[a] = known[b] = True
    return known


def invariance_scores(fields: np.ndarray, mass: np.ndarray, maps: np.ndarray) -> dict:
    """Per GISIF, the worst relative invariance error over the maps, and the overall worst."""
    errors = invariance_errors(fields, mass, maps).max(axis=0)
    return {"per_gisif": errors.tolist(), "max": float(errors.max()), "median": float(np.median(errors))}


#: Geodesic error radii of the mirror error curve (Kim et al. 2011), as fractions of √area.
CURVE_RADII = np.linspace(0.0, 0.25, 26)


def pair_errors(mappings: dict[str, np.ndarray], a: np.ndarray, b: np.ndarray, geodesics: GeodesicDistances,
                area: float) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """For every pair ``a[i] ↔ b[i]``: whether it counts (``b[i]`` farther than ``PAIR_SEPARATION``·√area from
    ``a[i]``) and, per named vertex map, the geodesic distance from its image of ``a[i]`` to ``b[i]``, in units
    of √area. One heat solve per pair serves all maps.

    Returns ``(counted, errors)``: a (len(a),) bool mask and, per map, a (len(a),) float array.
    """
    scale = np.sqrt(area)
    counted = np.zeros(len(a), dtype=bool)
    errors = {name: np.empty(len(a)) for name in mappings}
    for i, (source, d) in enumerate(zip(a, geodesics.from_vertices(b))):
        counted[i] = d[source] > PAIR_SEPARATION * scale
        for name, mapping in mappings.items():
            errors[name][i] = d[mapping[source]] / scale
    return counted, errors


def mirror_errors(mappings: dict[str, np.ndarray], a: np.ndarray, b: np.ndarray, geodesics: GeodesicDistances,
                  area: float) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """``pair_errors`` over the counted pairs only: ``(counted, errors)`` with the errors of the counted pairs."""
    counted, errors = pair_errors(mappings, a, b, geodesics, area)
    return counted, {name: e[counted] for name, e in errors.items()}


def mirror_hits(mappings: dict[str, np.ndarray], a: np.ndarray, b: np.ndarray, geodesics: GeodesicDistances,
                area: float) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Which pairs count (``mirror_errors``) and, per named vertex map, whether it sends each counted ``a[i]``
    within ``HIT_RADIUS``·√area (geodesic) of ``b[i]``.

    Returns ``(counted, hits)``: a (len(a),) bool mask and, per map, a bool array over the counted pairs.
    """
    counted, errors = mirror_errors(mappings, a, b, geodesics, area)
    return counted, {name: e <= HIT_RADIUS for name, e in errors.items()}


def error_curve(errors: np.ndarray, radii: np.ndarray = CURVE_RADII) -> np.ndarray:
    """Fraction of ``errors`` (geodesic, in units of √area) at most each radius: the curve of Kim et al. 2011.

    Examples
    --------
    >>> error_curve(np.array([0.0, 0.03, 0.2]), np.array([0.0, 0.05, 0.25])).round(3).tolist()
    [0.333, 0.667, 1.0]
    """
    if len(errors) == 0:
        return np.full(len(radii), np.nan)
    return (errors[None, :] <= radii[:, None] + 1e-12).mean(axis=1)


def mirror_hit_rates(mappings: dict[str, np.ndarray], a: np.ndarray, b: np.ndarray,
                     geodesics: GeodesicDistances, area: float) -> dict[str, float]:
    """For each named vertex map: the fraction of sources ``a[i]`` (whose true mirror ``b[i]`` is farther
    than ``PAIR_SEPARATION``·√area) mapped within ``HIT_RADIUS``·√area (geodesic) of ``b[i]`` (``mirror_hits``)."""
    _, hits = mirror_hits(mappings, a, b, geodesics, area)
    return {name: float(h.mean()) if len(h) else float("nan") for name, h in hits.items()}


def isometric_distortions(mappings: dict[str, np.ndarray], sources: np.ndarray, targets: np.ndarray,
                          geodesics: GeodesicDistances, area: float) -> dict[str, float]:
    """For each named vertex map ``T``: the mean of ``|d(x, y) − d(T(x), T(y))| / √area`` over ``x`` in
    ``sources`` and ``y`` in ``targets`` (``gisif.symmetry.maps.measures.GeodesicDistortion``).

    Examples
    --------
    >>> from gisif.synthetic import creature
    >>> c = creature(1)
    >>> g, ids = GeodesicDistances(c.shape), np.arange(0, c.shape.n_vertices, 50)
    >>> d = isometric_distortions({"mirror": c.perms[1]}, ids[:5], ids, g, 1.0)
    >>> d["mirror"] < 1e-3
    True
    """
    n = len(next(iter(mappings.values())))
    measure = GeodesicDistortion(geodesics, np.sqrt(area), sources, targets, n)
    return {name: measure(T) for name, T in mappings.items()}


def mirror_distortions(mappings: dict[str, np.ndarray], a: np.ndarray, b: np.ndarray,
                       geodesics: GeodesicDistances, area: float, rng: np.random.Generator) -> dict[str, float]:
    """``isometric_distortions`` of each named map and of the pairs' own map (``"ground_truth"``,
    ``directed_pair_map``), from ``DISTORTION_SOURCES`` sources drawn with ``rng`` among the listed
    sources ``a`` to every listed source (``mappings`` are maps of all vertices)."""
    listed = np.unique(a)
    chosen = rng.choice(listed, size=min(DISTORTION_SOURCES, len(listed)), replace=False)
    truth = directed_pair_map(a, b, len(next(iter(mappings.values()))))
    return isometric_distortions({**mappings, "ground_truth": truth}, chosen, listed, geodesics, area)


def local_stretch(T: np.ndarray, ids: np.ndarray, shape, geodesics: GeodesicDistances,
                  domain: np.ndarray | None = None) -> np.ndarray:
    """For each vertex ``x`` of ``ids``: the mean over its mesh neighbours ``u`` (in ``domain``) of
    ``d(T(x), T(u)) / d(x, u)`` (both geodesic, so the heat method's bias at one edge cancels); 1 for
    an isometry, well above 1 where the map jumps (NaN for a vertex with no neighbour in ``domain``).

    Examples
    --------
    >>> from gisif.synthetic import creature
    >>> c = creature(1)
    >>> s = local_stretch(c.perms[1], np.arange(10), c.shape, GeodesicDistances(c.shape))
    >>> bool(np.all(np.abs(s - 1) < 0.15))
    True
    """
    from ..symmetry.minima import neighbourhood_graph

    graph = neighbourhood_graph(shape).tocsr()
    inside = np.ones(shape.n_vertices, bool) if domain is None else domain
    stretch = np.full(len(ids), np.nan)
    for row, x in enumerate(ids):
        ring = [u for u in graph[x].indices if inside[u] and u != x]
        if ring:
            mapped, here = geodesics.from_vertex(T[x])[T[ring]], geodesics.from_vertex(x)[ring]
            stretch[row] = np.mean(mapped / np.maximum(here, 1e-300))
    return stretch


def orbit_precision_recall(found: np.ndarray, truth: np.ndarray, geodesics: GeodesicDistances,
                           area: float) -> tuple[float, float]:
    """Precision (found points within ``HIT_RADIUS``·√area of a true orbit point) and recall (the converse)."""
    tolerance = HIT_RADIUS * np.sqrt(area)
    D = np.array([d[found] for d in geodesics.from_vertices(np.unique(truth))])  # (|truth|, |found|)
    close = D <= tolerance
    return float(close.any(axis=0).mean()), float(close.any(axis=1).mean())


def segmentation_symmetry(labels: np.ndarray, maps: np.ndarray, known: np.ndarray | None = None) -> float:
    """Fraction of vertices (those of the mask ``known``, all by default) whose label equals the label of
    their symmetric partner (over all maps)."""
    known = np.ones(len(labels), dtype=bool) if known is None else known
    return float(np.mean([(labels == labels[T])[known] for T in maps]))


def mirror_scores(mappings: dict[str, np.ndarray], a: np.ndarray, b: np.ndarray, geodesics: GeodesicDistances,
                  area: float) -> dict:
    """The mirror maps against the ground-truth pairs ``a[i] ↔ b[i]``, both ways the field reports them.

    ``mirror_hit_rate`` and ``mirror_error_curve``: over the pairs whose partners lie farther apart than
    ``PAIR_SEPARATION``·√area (the counted pairs, ``mirror_errors``). ``mirror_all_pairs``: over every pair,
    as Kim et al. 2011 and BCICP's ``eval_pMap`` count them: per map the ``hit_rate`` (geodesic error within
    ``HIT_RADIUS``·√area), the ``mean_error`` (geodesic error / √area) and the ``error_curve`` at
    ``CURVE_RADII``. ``mirror_protocol`` states the radii, their unit and which pairs count.
    """
    counted, every = pair_errors(mappings, a, b, geodesics, area)
    radii = CURVE_RADII.round(4).tolist()
    return {
        "mirror_hit_rate": {name: float(np.mean(e[counted] <= HIT_RADIUS)) if counted.any() else float("nan")
                            for name, e in every.items()},
        "mirror_error_curve": {"radii": radii, **{name: error_curve(e[counted]).tolist() for name, e in every.items()}},
        "mirror_all_pairs": {name: {"hit_rate": float(np.mean(e <= HIT_RADIUS)), "mean_error": float(e.mean()),
                                    "error_curve": error_curve(e).tolist()} for name, e in every.items()},
        "mirror_protocol": {"hit_radius": HIT_RADIUS, "unit": "sqrt(area)", "distance": "geodesic (heat method)",
                            "curve_radii_unit": "sqrt(area)", "counted_pairs": int(counted.sum()), "pairs": len(a),
                            "counted": f"mirror_hit_rate and mirror_error_curve: the pairs whose partners lie farther "
                                       f"apart than {PAIR_SEPARATION}*sqrt(area); mirror_all_pairs: every pair"},
    }


def orbit_scores(x, maps: np.ndarray, verified: np.ndarray | None, candidates: np.ndarray, sources: int,
                 rng: np.random.Generator) -> dict:
    """Orbit precision and recall (``orbit_precision_recall``) over ``sources`` seeded sources among
    ``candidates``, each orbit as ``gisif orbits`` finds it (``gisif.symmetry.applications.orbits.orbit_of`` with the
    ``verified`` maps); the truth is the source and its images under ``maps``."""
    precision, recall = [], []
    for source in rng.choice(candidates, size=min(sources, len(candidates)), replace=False):
        orbit = orbit_of(x, int(source), verified)
        p, r = orbit_precision_recall(orbit.ids, np.append(maps[:, source], source), x.geodesics, x.area)
        precision.append(p)
        recall.append(r)
    return {"orbit_precision": float(np.mean(precision)), "orbit_recall": float(np.mean(recall))}


def evaluate(analysis, maps: np.ndarray, pairs: tuple[np.ndarray, np.ndarray] | None = None,
             sources: int = 50, clusters: int = 6, seed: int = 0, refine_k: int = SymmetryParams.refine_k,
             cache=None, smoothing: float = SMOOTHING, progress: Callable[[str], None] | None = None,
             params: SymmetryParams | None = None, threads: int = 1) -> dict:
    """All scores of one analysis against ground truth.

    Parameters
    ----------
    analysis : gisif.analysis.pipeline.Analysis
    maps : (|G|, n) symmetry maps (from a ``.symmetry.npz`` or ``pair_maps``)
    pairs : (a, b), optional
        ``.vts`` pairs; enables the mirror scores (``mirror_scores``) and ``mirror_distortion``. The other
        scores then use only the vertices the pairs list (``maps`` sends the others to themselves,
        which would count as symmetric).
    sources : int
        Random source vertices (seeded) for the orbit scores (orbits as ``gisif orbits`` finds them: with
        the refined mirror map as a verified map when its report accepts it).
    clusters : int
        K of the segmentation scored by ``segmentation_symmetry``.
    refine_k : int
        Eigenpairs the mirror-map refinement grows to (``params.refine_k`` when ``params`` is given).
    cache : gisif.spectral.cache.SpectrumCache, optional
        Where a spectrum the analysis does not hold is looked up and stored.
    smoothing : float
        Diffusion of the SFE before the segmentation (``gisif.symmetry.applications.segmentation.segment_analysis``).
    progress : callable, optional
        Called with the name of each stage as it starts (the mirror maps' stages included).
    params : SymmetryParams, optional
        The mirror maps' parameters (``SymmetryParams(refine_k=refine_k)`` by default).
    threads : int, optional
        Cores of the eigensolve (where eigenpairs are still to solve) and of the nearest-neighbour searches (the
        maps do not depend on it).

    Returns
    -------
    dict with ``invariance``, ``orbit_precision``, ``orbit_recall``, ``segmentation_symmetry``, ``mirror_maps``
    (per map its ``gisif.symmetry.mirror.report.MapReport``) and, with pairs, the ``mirror_scores``
    (``mirror_hit_rate``, ``mirror_error_curve``, ``mirror_all_pairs``, ``mirror_protocol``) and
    ``mirror_distortion`` (``isometric_distortions`` of ``raw``, ``refined`` and the pairs' own map
    ``ground_truth``, from ``DISTORTION_SOURCES`` seeded sources to every listed source vertex).
    """
    params = params or SymmetryParams(refine_k=refine_k)
    context = SymmetryContext(progress, workers=threads)
    x = analysis.symmetry_input(params.refine_k, cache, threads)
    found = analysis.mirror_maps(params, cache, context)
    context.report("orbits")
    rng = np.random.default_rng(seed)
    n = x.n
    known = np.ones(n, dtype=bool) if pairs is None else listed_vertices(*pairs, n)
    scores = {"invariance": invariance_scores(analysis.gisifs, x.spectrum.mass * known, maps),
              **orbit_scores(x, maps, accepted_mirror(found), np.flatnonzero(known), sources, rng)}
    context.report("segmentation")
    scores["segmentation_symmetry"] = segmentation_symmetry(segment_analysis(x, clusters, seed, smoothing), maps, known)
    scores["mirror_maps"] = {name: report.as_dict() for name, report in found.reports.items()}
    if pairs is not None:
        mappings = {"raw": found.raw, "refined": found.refined}
        context.report("mirror scores")
        scores.update(mirror_scores(mappings, *pairs, x.geodesics, x.area))
        context.report("distortion")
        scores["mirror_distortion"] = mirror_distortions(mappings, *pairs, x.geodesics, x.area, rng)
    return scores


def exact_groups(eigenvalues: np.ndarray, rtol: float = 1e-9) -> np.ndarray:
    """Groups of eigenvalues equal to ``rtol`` relative precision: the multiplicities of an exactly symmetric mesh.

    Examples
    --------
    >>> exact_groups(np.array([0.0, 2.0, 2.0 + 1e-12, 3.0])).tolist()
    [[0, 1], [1, 3], [3, 4]]
    """
    return ranges(np.flatnonzero(np.diff(eigenvalues) > rtol * max(abs(eigenvalues[-1]), 1.0)) + 1, len(eigenvalues))


def transferred_groups(reference, reference_V: np.ndarray, spectrum, V: np.ndarray) -> np.ndarray:
    """True groups of a perturbed shape: each eigenvector joins the reference group it overlaps most.

    The reference (an exactly symmetric mesh and its ``exact_groups``) is sampled at
    the nearest reference vertex of each vertex; eigenvector j of the perturbed shape
    belongs to the group ``g`` maximizing ``Σ_{i∈g} ⟨ψ_i, φ_j⟩²_S``. Where a
    perturbation interleaves eigenvalues of different groups (a crossing), the
    smallest consecutive range holding all of them is one group: the summed group
    is what stays invariant.
    """
    from scipy.spatial import cKDTree

    nearest = cKDTree(reference_V).query(V)[1]
    overlap = reference.eigenvectors[nearest].T @ (spectrum.mass[:, None] * spectrum.eigenvectors)
    owner = np.array([(overlap[a:b] ** 2).sum(axis=0) for a, b in exact_groups(reference.eigenvalues)]).argmax(0)
    last = {label: j for j, label in enumerate(owner)}
    groups, start = [], 0
    while start < len(owner):
        stop, j = last[owner[start]], start
        while j <= stop:
            stop = max(stop, last[owner[j]])
            j += 1
        groups.append([start, stop + 1])
        start = stop + 1
    return np.array(groups, dtype=np.int64)


def grouping_scores(found: np.ndarray, truth: np.ndarray, count: int = 50) -> tuple[bool, float]:
    """Whether the groups of the first ``count`` eigenvalues are exactly the true ones, and the fraction of
    those eigenvalues whose group is right.

    Examples
    --------
    >>> grouping_scores(np.array([[0, 1], [1, 3], [3, 4]]), np.array([[0, 1], [1, 2], [2, 3], [3, 4]]), 4)
    (False, 0.5)
    """
    def owner(groups):
        return {i: (int(a), int(b)) for a, b in groups for i in range(a, b)}

    mine, true = owner(found), owner(truth)
    right = [mine.get(i) == true.get(i) for i in range(count)]
    return all(right), float(np.mean(right))


def match_elements(found: np.ndarray, truth: np.ndarray, V: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For each true map, the found map nearest to it (mean Euclidean distance of the images) and that distance.

    Examples
    --------
    >>> V = np.array([[0.0, 0, 0], [1.0, 0, 0], [2.0, 0, 0]])
    >>> match_elements(np.array([[2, 1, 0], [0, 1, 2]]), np.array([[0, 1, 2]]), V)[0].tolist()
    [1]
    """
    distances = np.array([np.linalg.norm(V[found] - V[T][None], axis=2).mean(axis=1) for T in truth])
    best = distances.argmin(axis=1)
    return best, distances[np.arange(len(truth)), best]


def symmetry_scores(found, truth: np.ndarray, V: np.ndarray, area: float) -> dict:
    """Scores of the symmetries ``found`` (``gisif.symmetry.group.Symmetries``) against the true maps ``truth``.

    Each true map is matched to the nearest found one (``match_elements``).

    Returns
    -------
    dict
        ``found`` and ``true`` (numbers of elements), ``recovered`` (true elements whose match is
        distinct and within 0.01·√area), ``exact_fraction`` (per true element, the fraction of vertices
        its match maps to the same vertex), ``mean_error`` (per true element, mean Euclidean image
        distance / √area), ``table_correct`` (every product of true elements matched to the match of
        their product, in the found table) and ``name``.

    Examples
    --------
    >>> from gisif.synthetic import cup
    >>> from gisif.analysis.pipeline import analyze
    >>> from gisif.symmetry.group import symmetries
    >>> c = cup(1)
    >>> a = analyze(c.shape, k=30)
    >>> s = symmetry_scores(symmetries(a.symmetry_input()), c.perms, c.shape.V, a.spectrum.area)
    >>> s["recovered"], s["table_correct"], s["name"]
    (2, True, 'Cs')
    """
    match, error = match_elements(found.maps, truth, V)
    error = error / np.sqrt(area)
    close = error <= 0.01
    recovered = len(set(match[close].tolist()))
    true_table = np.array([match_elements(truth, np.array([a[b] for b in truth]), V)[0] for a in truth])
    table_correct = bool(len(set(match.tolist())) == len(truth)
                         and np.array_equal(found.table[np.ix_(match, match)], match[true_table]))
    return {"found": int(found.order), "true": int(len(truth)), "recovered": recovered,
            "exact_fraction": [float(np.mean(found.maps[m] == T)) for m, T in zip(match, truth)],
            "mean_error": error.tolist(), "table_correct": table_correct, "name": found.name}
