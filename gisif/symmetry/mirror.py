"""Mirror maps for shapes with a dominant reflection: raw SFD matches, refined by functional maps."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from scipy.spatial import cKDTree

from ..errors import ParameterError
from ..invariants.selfmap import EXCLUDE, SAMPLE, sample_vertices, sfd_self_map
from ..spectral.cache import cached_eigenpairs
from ..spectral.operators import laplace_beltrami
from ..spectral.spectrum import Spectrum
from ..threads import budget

#: Eigenpairs the refinement of a mirror map grows its basis to (``gisif mirror --refine-k``).
REFINE_K = 200

#: Eigenfunctions the refinement starts from.
REFINE_START = 6

#: Largest vertex set whose spectral nearest neighbours a k-d tree finds (beyond it, blocked matrix products).
KD_TREE_LIMIT = 6000

#: Weight of the orientation terms in the refinement's involutions (``oriented_involution``).
ORIENTATION_WEIGHT = 4.0

#: SFE columns whose gradient pairs give the antisymmetric functions of the refinement (``orientation_functions``).
ORIENTATION_FIELDS = 6

#: A refined map that reverses the orientation less than this (``map_orientation`` above it) is refined again
#: with the orientation terms, and the more reversing of the two is kept.
ORIENTED = -0.5

#: A vertex counts as fixed by a map when its image is within this fraction of √area (Euclidean).
FIXED_BAND = 0.05

#: Largest area fraction a mirror map may fix (``map_report``): a left-right mirror fixes a band around its plane.
MAX_FIXED = 0.3


def functional_map(spectrum: Spectrum, T: np.ndarray, K: int, ids: np.ndarray | None = None) -> np.ndarray:
    """(K, K) matrix ``C`` of the self-map ``T`` in the first K eigenfunctions, ``Φ_K[T] ≈ Φ_K C``.

    Over all vertices it is ``Φ_Kᵀ S Φ_K[T]``; over a vertex sample ``ids`` it is the
    mass-weighted least-squares fit of ``Φ_K[T(i)] ≈ Φ_K(i) C`` on the sample
    (the same matrix when the sample is every vertex).
    """
    Phi = spectrum.eigenvectors[:, :K]
    if ids is None or len(ids) == len(Phi):
        return Phi.T @ (spectrum.mass[:, None] * Phi[T])
    root = np.sqrt(spectrum.mass[ids])[:, None]
    return np.linalg.lstsq(root * Phi[ids], root * Phi[T[ids]], rcond=None)[0]


def nearest_rows(queries: np.ndarray, points: np.ndarray, block: int = 2048) -> np.ndarray:
    """Index of the nearest row of ``points`` to each row of ``queries`` (Euclidean), by blocked BLAS products.

    In the hundreds of dimensions of a spectral embedding a k-d tree of many
    points degenerates to a slow exhaustive search; this one is exhaustive too,
    but in matrix products (20k points in 200 dimensions: seconds instead of a minute).

    Examples
    --------
    >>> P = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 2.0]])
    >>> nearest_rows(np.array([[0.9, 0.1], [0.1, 1.5]]), P).tolist()
    [1, 2]
    """
    squared = (points * points).sum(axis=1)
    result = np.empty(len(queries), dtype=np.int64)
    for lo in range(0, len(queries), block):
        q = queries[lo:lo + block]
        result[lo:lo + block] = np.argmin(squared[None, :] - 2.0 * (q @ points.T), axis=1)
    return result


def spectral_weights(eigenvalues: np.ndarray) -> np.ndarray:
    """Column weights ``√(λ₁/λ)`` of the Global Point Signature (Rustamov 2007), 1 for λ ≤ λ₁.

    They make the distance between spectral coordinates a diffusion-like distance,
    dominated by the low, most nearly symmetric eigenfunctions.

    Examples
    --------
    >>> spectral_weights(np.array([0.0, 2.0, 8.0])).tolist()
    [1.0, 1.0, 0.5]
    """
    positive = eigenvalues[eigenvalues > 1e-9 * max(float(eigenvalues.max()), 1e-300)]
    first = positive[0] if len(positive) else 1.0
    return np.sqrt(first / np.maximum(eigenvalues, first))


def point_map(spectrum: Spectrum, C: np.ndarray, ids: np.ndarray | None = None) -> np.ndarray:
    """The vertex map whose spectral rows best match ``Φ_K C``: ``T(i) = argmin_j ‖(Φ_K(j) − Φ_K(i) C) W‖``,
    with the Global Point Signature weights ``W`` (``spectral_weights``); ``i`` and ``j`` range over
    ``ids`` (all vertices by default). Returns vertex ids, one per ``i``. The k-d tree's queries run on
    ``gisif.threads.budget()`` threads (each query alone: the same result on any number)."""
    K = C.shape[0]
    ids = np.arange(len(spectrum.mass)) if ids is None else ids
    Phi = spectrum.eigenvectors[ids, :K]
    w = spectral_weights(spectrum.eigenvalues[:K])
    if len(ids) <= KD_TREE_LIMIT:  # a k-d tree prunes well at this size (GPS weights shrink the high dimensions)
        return ids[cKDTree(Phi * w).query((Phi @ C) * w, workers=budget())[1]]
    return ids[nearest_rows((Phi @ C) * w, Phi * w)]


def symmetry_functional_map(spectrum: Spectrum, groups: np.ndarray, T: np.ndarray, K: int,
                            ids: np.ndarray | None = None) -> np.ndarray:
    """The isometry-constrained functional map of ``T`` on the first ``K`` eigenfunctions.

    An intrinsic symmetry maps every eigenspace onto itself by an orthogonal
    transformation, so its functional map is block diagonal along the groups,
    with orthogonal blocks (±1 for simple eigenvalues). Each block is the
    orthogonal matrix nearest (Procrustes) to the block of ``T``'s functional map
    (over the vertex sample ``ids``, see ``functional_map``).
    """
    raw = functional_map(spectrum, T, K, ids)
    C = np.zeros((K, K))
    for a, b in groups:
        if a >= K:
            break
        b = min(b, K)
        U, _, Wt = np.linalg.svd(raw[a:b, a:b])
        C[a:b, a:b] = U @ Wt
    return C


def nearest_involution(C: np.ndarray) -> np.ndarray:
    """The orthogonal involution nearest to ``C`` (Frobenius): ``sign`` of its symmetric part.

    A reflection's functional map is orthogonal (it preserves the L²(S) inner
    product) and its own inverse, so it is symmetric with eigenvalues ±1. The
    nearest such matrix to ``C`` is ``U sign(Λ) Uᵀ`` for ``(C + Cᵀ)/2 = U Λ Uᵀ``;
    it keeps any block-diagonal structure of ``C``.

    Examples
    --------
    >>> C = nearest_involution(np.array([[0.9, 0.2], [0.0, -1.1]]))
    >>> bool(np.allclose(C @ C, np.eye(2)) and np.allclose(C, C.T))
    True
    >>> (np.round(nearest_involution(np.diag([0.8, -0.3])), 6) + 0.0).tolist()  # + 0.0: no "-0.0"
    [[1.0, 0.0], [0.0, -1.0]]
    """
    w, U = np.linalg.eigh((C + C.T) / 2)
    return (U * np.where(w < 0, -1.0, 1.0)) @ U.T


def triangle_gradients(V: np.ndarray, F: np.ndarray, fields: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per-face gradients of piecewise-linear vertex fields, unit face normals and face areas.

    Returns ``(G, normals, areas)`` with ``G`` of shape (m, 3, c) for ``fields`` of shape (n, c).

    Examples
    --------
    >>> V = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0]])
    >>> G, normals, areas = triangle_gradients(V, np.array([[0, 1, 2]]), V[:, :1])  # f = x
    >>> G[0, :, 0].tolist(), np.abs(normals[0]).tolist(), float(areas[0])
    ([1.0, 0.0, 0.0], [0.0, 0.0, 1.0], 0.5)
    """
    opposite = [V[F[:, 2]] - V[F[:, 1]], V[F[:, 0]] - V[F[:, 2]], V[F[:, 1]] - V[F[:, 0]]]
    doubled = np.cross(opposite[2], -opposite[1])
    twice_area = np.linalg.norm(doubled, axis=1)
    normals = doubled / twice_area[:, None]
    G = sum(np.cross(normals, e)[:, :, None] * fields[F[:, i]][:, None, :] for i, e in enumerate(opposite))
    return G / twice_area[:, None, None], normals, twice_area / 2


def orientation_functions(V: np.ndarray, F: np.ndarray, fields: np.ndarray, mass: np.ndarray) -> np.ndarray:
    """The normal component ``⟨∇f × ∇g, n⟩`` of every pair of the (symmetric) ``fields``, (n, c(c−1)/2) vertex values.

    Under an intrinsic symmetry ``T`` that leaves ``f`` and ``g`` invariant, the
    gradients are carried along and the normal turns with the orientation, so
    these functions satisfy ``q∘T = −q`` for an orientation-reversing symmetry (a
    mirror) and ``q∘T = q`` for an orientation-preserving one (the identity); the
    orientation-aware functional maps of Ren et al. 2018 (BCICP) use the same
    operator. Face values are spread to the vertices by area (``mass`` lumps them).

    Examples
    --------
    >>> V = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0]])
    >>> q = orientation_functions(V, np.array([[0, 1, 2]]), V[:, :2], np.full(3, 1 / 6))
    >>> q.ravel().round(6).tolist()  # ∇x × ∇y = +n
    [1.0, 1.0, 1.0]
    """
    G, normals, areas = triangle_gradients(V, F, fields)
    first, second = np.triu_indices(fields.shape[1], 1)
    face = np.einsum("mi,mic->mc", normals, np.cross(G[:, :, first], G[:, :, second], axis=1)) * areas[:, None]
    spread = np.zeros((len(V), len(first)))
    for corner in range(3):
        np.add.at(spread, F[:, corner], face / 3)
    return spread / mass[:, None]


def oriented_involution(C: np.ndarray, symmetric: np.ndarray, antisymmetric: np.ndarray, weight: float,
                        groups: np.ndarray | None = None) -> np.ndarray:
    """The orthogonal involution nearest to ``C`` that keeps ``symmetric`` and negates ``antisymmetric`` coefficients.

    An orthogonal involution is ``I − 2P`` for the projector ``P`` on its −1
    eigenspace. ``‖X − C‖² + weight·(Σ‖X a − a‖² + Σ‖X b + b‖²)/count`` over unit
    columns ``a`` of ``symmetric`` and ``b`` of ``antisymmetric`` is linear in
    ``P``, so the minimum is the projector on the negative eigenvectors of
    ``(C + Cᵀ)/2 + weight·(A Aᵀ − B Bᵀ)/count``: ``nearest_involution`` for
    ``weight = 0``. With ``groups`` every block is solved alone (a symmetry keeps
    each eigenspace). The identity keeps every function and is excluded by any
    antisymmetric one.

    Examples
    --------
    >>> flip = oriented_involution(np.eye(2), np.zeros((2, 0)), np.array([[0.0], [1.0]]), 4.0)
    >>> flip.round(6).tolist()  # the identity map, told that the 2nd function is antisymmetric
    [[1.0, 0.0], [0.0, -1.0]]
    """
    def unit(columns):
        return columns / np.maximum(np.linalg.norm(columns, axis=0), 1e-300)

    A, B = unit(symmetric), unit(antisymmetric)
    count = max(A.shape[1] + B.shape[1], 1)
    target = (C + C.T) / 2 + weight * (A @ A.T - B @ B.T) / count
    K = len(C)
    blocks = [(0, K)] if groups is None else [(a, min(b, K)) for a, b in groups if a < K]
    X = np.zeros((K, K))
    for a, b in blocks:
        X[a:b, a:b] = nearest_involution(target[a:b, a:b])
    return X


def refine_mirror_map(spectrum: Spectrum, groups: np.ndarray, T: np.ndarray, start: int = REFINE_START,
                      stop: int | None = None, step: int = 2, constrained: int = 30,
                      symmetric: np.ndarray | None = None, antisymmetric: np.ndarray | None = None,
                      weight: float = 0.0, sample: int = SAMPLE) -> np.ndarray:
    """Refine a mirror map by a ZoomOut-style iteration (Melzi et al. 2019) restricted to involutions.

    Alternates between a functional map of the current point map and the point
    map of that functional map, growing the basis from ``start`` to ``stop``
    eigenfunctions by ``step``. Every functional map is replaced by the nearest
    orthogonal involution (``oriented_involution``): a mirror is its own inverse and
    preserves areas, so its functional map is symmetric with eigenvalues ±1;
    given ``symmetric`` and ``antisymmetric`` (n, c) functions (GISIFs and their
    ``orientation_functions``) and a ``weight``, it must also keep the first and
    negate the second, which excludes the identity (an involution too) and other
    orientation-preserving maps. Up to ``constrained`` eigenfunctions it is also
    block diagonal along the groups, which keeps the map a symmetry of each
    eigenspace; beyond that the higher eigenfunctions of a shape that is only
    nearly symmetric may mix across groups. Point maps are nearest neighbours in the
    Global Point Signature (``point_map``). On meshes of more than ``sample`` vertices
    the iteration runs on an area-weighted vertex sample, and only the last
    functional map is turned into a map of every vertex. Measured on the 45 shared
    FAUST/TOSCA shapes in docs/experiments/symmetry_generalization.md.

    Examples
    --------
    >>> import gisif
    >>> from gisif.synthetic import creature
    >>> c = creature(2)
    >>> a = gisif.analyze(c.shape, k=40)
    >>> exact = refine_mirror_map(a.spectrum, a.groups, c.perms[1])  # the true mirror stays where it is
    >>> bool(np.mean(exact == c.perms[1]) > 0.95)
    True
    """
    stop = spectrum.k if stop is None else min(stop, spectrum.k)
    n = len(spectrum.mass)
    project = spectrum.eigenvectors[:, :stop].T * spectrum.mass
    plus = project @ (np.zeros((n, 0)) if symmetric is None else symmetric)
    minus = project @ (np.zeros((n, 0)) if antisymmetric is None else antisymmetric)
    ids = sample_vertices(spectrum.mass, sample)
    T = T.copy()
    for K in range(start, stop + 1, step):
        C = oriented_involution(functional_map(spectrum, T, K, ids), plus[:K], minus[:K], weight,
                                groups if K <= constrained else None)
        T[ids] = point_map(spectrum, C, ids)
    if len(ids) == len(T) or stop < start:
        return T
    return point_map(spectrum, C)  # every vertex, from the last functional map


def map_orientation(T: np.ndarray, V: np.ndarray, F: np.ndarray) -> float:
    """Whether a vertex map keeps (+1) or reverses (−1) the orientation: the area-weighted mean over faces of the
    sign of the mapped triangle's normal against the surface normal where it lands (faces mapped to a
    degenerate triangle are left out; 0 when all are).

    Examples
    --------
    >>> from gisif.synthetic import creature
    >>> c = creature(1)
    >>> V, F = c.shape.V, c.shape.F
    >>> round(map_orientation(np.arange(len(V)), V, F), 6), round(map_orientation(c.perms[1], V, F), 6)
    (1.0, -1.0)
    """
    face_normals = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    vertex_normals = np.zeros_like(V)
    for corner in range(3):
        np.add.at(vertex_normals, F[:, corner], face_normals)
    TF = T[F]
    mapped = np.cross(V[TF[:, 1]] - V[TF[:, 0]], V[TF[:, 2]] - V[TF[:, 0]])
    sign = np.sign(np.einsum("ij,ij->i", mapped, vertex_normals[TF].sum(axis=1)))
    weight = np.linalg.norm(face_normals, axis=1) * (np.linalg.norm(mapped, axis=1) > 0)
    return float(weight @ sign / weight.sum()) if weight.sum() > 0 else 0.0


def fixed_fraction(T: np.ndarray, V: np.ndarray, mass: np.ndarray, band: float = FIXED_BAND) -> float:
    """Area fraction of the vertices that ``T`` moves by at most ``band``·√area (Euclidean).

    Examples
    --------
    >>> V = np.array([[0.0, 0, 0], [1, 0, 0], [2, 0, 0]])
    >>> fixed_fraction(np.array([0, 2, 1]), V, np.ones(3) / 3, band=0.5)
    0.3333333333333333
    """
    moved = np.linalg.norm(V[T] - V, axis=1)
    return float(mass[moved <= band * np.sqrt(mass.sum())].sum() / mass.sum())


def map_report(T: np.ndarray, shape, mass: np.ndarray) -> dict:
    """A mirror map's ``fixed_fraction``, ``orientation`` (``map_orientation``; None for a point cloud) and
    whether it is ``accepted`` as a mirror: it fixes at most ``MAX_FIXED`` of the area and, on a mesh,
    reverses the orientation.

    Examples
    --------
    >>> from gisif.synthetic import creature
    >>> from gisif.spectral.operators import laplace_beltrami
    >>> c = creature(1)
    >>> mass = laplace_beltrami(c.shape)[1]
    >>> map_report(c.perms[1], c.shape, mass)["accepted"], map_report(c.perms[0], c.shape, mass)["accepted"]
    (True, False)
    """
    fixed = fixed_fraction(T, shape.V, mass)
    orientation = None if shape.F is None else map_orientation(T, shape.V, shape.F)
    accepted = fixed <= MAX_FIXED and (orientation is None or orientation < 0)
    return {"fixed_fraction": fixed, "orientation": orientation, "accepted": bool(accepted)}


def accepted_mirror(T: np.ndarray, shape, mass: np.ndarray) -> np.ndarray | None:
    """``T`` as a (1, n) array of verified symmetry maps when ``map_report`` accepts it as a mirror, else None
    (the form ``gisif.symmetry_orbit`` takes as ``maps``).

    Examples
    --------
    >>> from gisif.synthetic import creature
    >>> c = creature(1)
    >>> uniform = np.full(c.shape.n_vertices, 1.0 / c.shape.n_vertices)
    >>> [None if m is None else m.shape for m in (accepted_mirror(T, c.shape, uniform) for T in c.perms)]
    [None, (1, 338)]
    """
    return T[None, :] if map_report(T, shape, mass)["accepted"] else None


def orientation_terms(analysis) -> tuple[np.ndarray | None, np.ndarray | None]:
    """The refinement's symmetric functions (the first ``ORIENTATION_FIELDS`` SFE columns) and their
    ``orientation_functions``; ``(None, None)`` for a point cloud."""
    shape = analysis.shape
    if shape.F is None:
        return None, None
    fields = analysis.sfe[:, :ORIENTATION_FIELDS]
    return fields, orientation_functions(shape.V, shape.F, fields, analysis.spectrum.mass)


def check_refine_k(refine_k: int) -> None:
    """Raise ``ParameterError`` unless ``refine_k`` reaches ``REFINE_START``, where the refinement starts.

    Examples
    --------
    >>> check_refine_k(200)
    >>> check_refine_k(4)
    Traceback (most recent call last):
    ...
    gisif.errors.ParameterError: refine_k = 4 must be at least 6 (the refinement starts from 6 eigenfunctions); pass a larger refine_k
    """
    if refine_k < REFINE_START:
        raise ParameterError(f"refine_k = {refine_k} must be at least {REFINE_START} (the refinement starts from "
                             f"{REFINE_START} eigenfunctions); pass a larger refine_k", arguments=("refine_k",))


def refinement_spectrum(analysis, k: int = REFINE_K, cache=None) -> Spectrum:
    """The first ``k`` eigenpairs of the analysis's operator: its own spectrum when it has them, else a new solve.

    ``k`` is capped at the number of vertices − 1.

    Examples
    --------
    >>> from gisif.synthetic import sphere
    >>> from gisif.analysis.pipeline import analyze
    >>> a = analyze(sphere(2).shape, k=10)
    >>> refinement_spectrum(a, 5).k, refinement_spectrum(a, 30).k
    (5, 30)
    """
    shape, params = analysis.shape, analysis.params
    k = min(k, shape.n_vertices - 1)
    if analysis.spectrum.k >= k:
        return analysis.spectrum.head(k)
    L, s = laplace_beltrami(shape, mass=params.mass, operator=params.operator)
    return cached_eigenpairs(shape, L, s, k, params.operator, params.mass, cache)


def mirror_maps(analysis, refine_k: int = REFINE_K, cache=None,
                progress: Callable[[str], None] | None = None, sample: int = SAMPLE) -> tuple[np.ndarray, np.ndarray]:
    """The raw mirror map of an analysis (SFD matches beyond ``EXCLUDE``·√area) and its refinement to ``refine_k``
    eigenpairs.

    Parameters
    ----------
    analysis : gisif.analysis.pipeline.Analysis
    refine_k : int
        Eigenpairs the refinement grows its basis to (``REFINE_K``; more than the
        analysis has costs one more solve, through ``cache`` when given).
    cache : gisif.spectral.cache.SpectrumCache, optional
    progress : callable, optional
        Called with the name of each stage as it starts.
    sample : int
        Meshes of more vertices refine on an area-weighted sample of this many (``refine_mirror_map``).

    Returns
    -------
    raw, refined : (n,) int arrays of vertex ids

    Examples
    --------
    >>> from gisif.synthetic import creature
    >>> from gisif.analysis.pipeline import analyze
    >>> c = creature(2)
    >>> raw, refined = mirror_maps(analyze(c.shape, k=40), refine_k=60)
    >>> bool(np.mean(refined == c.perms[1]) > 0.95)
    True
    """
    check_refine_k(refine_k)
    report = progress or (lambda stage: None)
    report("raw mirror map")
    raw = sfd_self_map(analysis.sfe, analysis.shape.V, EXCLUDE * np.sqrt(analysis.spectrum.area))
    report(f"spectrum for the refinement (k = {refine_k})")
    spectrum = refinement_spectrum(analysis, refine_k, cache)
    return raw, refine_mirror(analysis, spectrum, raw, report, sample)


def refine_mirror(analysis, spectrum: Spectrum, T: np.ndarray, progress: Callable[[str], None] | None = None,
                  sample: int = SAMPLE) -> np.ndarray:
    """``gisif mirror``'s refinement of a mirror map ``T``: ``refine_mirror_map`` on ``spectrum``, then ``reoriented``.

    ``mirror_maps`` applies it to the raw SFD map, ``gisif.symmetries`` to each orientation-reversing
    involution it finds (one code path for both).

    Parameters
    ----------
    analysis : gisif.analysis.pipeline.Analysis
    spectrum : Spectrum
        The refinement's eigenpairs (``refinement_spectrum``).
    T : (n,) int array
        The map to refine.
    progress : callable, optional
        Called with the name of each stage as it starts.
    sample : int
        Meshes of more vertices refine on an area-weighted sample of this many.

    Returns
    -------
    (n,) int array of vertex ids

    Examples
    --------
    >>> from gisif.synthetic import creature
    >>> from gisif.analysis.pipeline import analyze
    >>> c = creature(2)
    >>> a = analyze(c.shape, k=60)
    >>> bool(np.mean(refine_mirror(a, a.spectrum, c.perms[1]) == c.perms[1]) > 0.95)
    True
    """
    report = progress or (lambda stage: None)
    report("refinement")
    refined = refine_mirror_map(spectrum, analysis.groups, T, sample=sample)
    return reoriented(analysis, spectrum, T, refined, report, sample)


def reoriented(analysis, spectrum: Spectrum, raw: np.ndarray, refined: np.ndarray,
               report: Callable[[str], None], sample: int = SAMPLE) -> np.ndarray:
    """``refined``, or where it is rejected (``map_report``) or reverses the orientation less than ``ORIENTED``, the
    more orientation-reversing of it and a refinement of ``raw`` with the orientation terms (``orientation_terms``).

    The plain refinement can converge to the identity or another orientation-preserving
    map (an involution too); the orientation terms exclude them but cost a few
    hit-rate points on shapes where the plain refinement is right (measured on the 45
    shared FAUST/TOSCA shapes, docs/experiments/symmetry_generalization.md).
    """
    first = map_report(refined, analysis.shape, spectrum.mass)
    symmetric, antisymmetric = orientation_terms(analysis)
    if symmetric is None or (first["accepted"] and first["orientation"] <= ORIENTED):
        return refined
    report("refinement with orientation terms")
    second = refine_mirror_map(spectrum, analysis.groups, raw, symmetric=symmetric, antisymmetric=antisymmetric,
                               weight=ORIENTATION_WEIGHT, sample=sample)
    return second if map_orientation(second, analysis.shape.V, analysis.shape.F) < first["orientation"] else refined
