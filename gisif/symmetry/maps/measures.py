"""Ground-truth-free measures of a self-map: how far it is from a symmetry, and of which kind.

One definition of each, used by the mirror search, the group search, orbits, ``gisif evaluate``
and the viewer: the eigenspace residual (how far the map is from mapping each eigenspace
onto itself), the orientation (whether it keeps or reverses it), the fixed area and fixed
vertices, the geodesic distortion and the confidence made of it, and the distance between
two maps (``DiffusionProbe``).
"""

from __future__ import annotations


import numpy as np

from ...invariants.selfmap import sample_vertices
from ...spectral.spectrum import Spectrum
from .fmaps import symmetry_functional_map


def eigenspace_residual(spectrum: Spectrum, groups: np.ndarray, T: np.ndarray, constrained: int,
                        ids: np.ndarray | None = None) -> float:
    """How far ``T`` is from mapping the eigenspaces onto themselves: ``‖Φ[T] − Φ C‖_S / ‖Φ‖_S`` over every
    group, with ``C`` the block-orthogonal fit (``symmetry_functional_map``, blocks along the groups up to
    ``constrained`` eigenfunctions). 0 for an exact symmetry, about √2 for a map unrelated to the eigenspaces.
    With ``ids`` both the fit and the norms are taken over that vertex sample only (an estimate for maps known
    there alone).

    Examples
    --------
    >>> import gisif.synthetic
    >>> s = gisif.synthetic.star(2)
    >>> a, rotation = gisif.analyze(s.shape, k=30), s.perms[3]
    >>> eigenspace_residual(a.spectrum, a.groups, rotation, 30) < 1e-6
    True
    >>> eigenspace_residual(a.spectrum, a.groups, rotation, 30, np.arange(0, s.shape.n_vertices, 3)) < 1e-6
    True
    """
    K = int(groups[-1, 1])
    ids = np.arange(len(T)) if ids is None else ids
    Phi = spectrum.eigenvectors[:, :K]
    difference = Phi[T[ids]] - Phi[ids] @ symmetry_functional_map(spectrum, groups, T, K, constrained, ids)
    mass = spectrum.mass[ids]
    return float(np.sqrt((mass @ difference**2).sum() / (mass @ Phi[ids] ** 2).sum()))


def face_orientations(T: np.ndarray, V: np.ndarray, F: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per face: the sign of its image's normal against the surface normal where the image lands (+1 keeps,
    −1 reverses, 0 for a face mapped to a degenerate triangle) and the face's doubled area."""
    face_normals = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    vertex_normals = np.zeros_like(V)
    for corner in range(3):
        np.add.at(vertex_normals, F[:, corner], face_normals)
    TF = T[F]
    mapped = np.cross(V[TF[:, 1]] - V[TF[:, 0]], V[TF[:, 2]] - V[TF[:, 0]])
    sign = np.sign(np.einsum("ij,ij->i", mapped, vertex_normals[TF].sum(axis=1)))
    return sign * (np.linalg.norm(mapped, axis=1) > 0), np.linalg.norm(face_normals, axis=1)


def map_orientation(T: np.ndarray, V: np.ndarray, F: np.ndarray) -> float:
    """Whether a vertex map keeps (+1) or reverses (−1) the orientation: the area-weighted mean of
    ``face_orientations`` over the faces not mapped to a degenerate triangle (0 when all are).

    Examples
    --------
    >>> from gisif.synthetic import creature
    >>> c = creature(1)
    >>> V, F = c.shape.V, c.shape.F
    >>> round(map_orientation(np.arange(len(V)), V, F), 6), round(map_orientation(c.perms[1], V, F), 6)
    (1.0, -1.0)
    """
    sign, area = face_orientations(T, V, F)
    weight = area * (sign != 0)
    return float(weight @ sign / weight.sum()) if weight.sum() > 0 else 0.0


def displacements(T: np.ndarray, V: np.ndarray) -> np.ndarray:
    """How far ``T`` moves each vertex (Euclidean).

    Examples
    --------
    >>> displacements(np.array([1, 0]), np.array([[0.0, 0, 0], [3.0, 4, 0]])).tolist()
    [5.0, 5.0]
    """
    return np.linalg.norm(V[T] - V, axis=1)


def fixed_fraction(T: np.ndarray, V: np.ndarray, mass: np.ndarray, radius: float) -> float:
    """Area fraction of the vertices that ``T`` moves by at most ``radius`` (``displacements``).

    Examples
    --------
    >>> V = np.array([[0.0, 0, 0], [1, 0, 0], [2, 0, 0]])
    >>> fixed_fraction(np.array([0, 2, 1]), V, np.ones(3) / 3, radius=0.5)
    0.3333333333333333
    """
    return float(mass[displacements(T, V) <= radius].sum() / mass.sum())


def fixed_vertices(T: np.ndarray, V: np.ndarray, radius: float) -> np.ndarray:
    """The vertices that ``T`` moves by at most ``radius`` (``displacements``).

    Examples
    --------
    >>> fixed_vertices(np.array([0, 2, 1]), np.array([[0.0, 0, 0], [1, 0, 0], [2, 0, 0]]), 0.5).tolist()
    [0]
    """
    return np.flatnonzero(displacements(T, V) <= radius)


def half_edge(shape) -> float:
    """Half the mean edge length of a mesh: the radius within which a symmetry element's vertices count as
    its fixed points (``Symmetries.fixed_points``; exact synthetic maps fix vertices exactly).

    Examples
    --------
    >>> from gisif.shapes.shape import Shape
    >>> half_edge(Shape(np.array([[0.0, 0, 0], [2, 0, 0], [0, 2, 0]]), np.array([[0, 1, 2]])))
    1.0
    """
    V, F = shape.V, shape.F
    return 0.5 * float(np.linalg.norm(V[F[:, 0]] - V[F[:, 1]], axis=1).mean())


class GeodesicDistortion:
    """The mean geodesic distortion ``|d(x, y) − d(T x, T y)| / scale`` of vertex maps, ``x`` over the vertices
    ``sources`` and ``y`` over ``targets`` (``sampled``: seeded area-weighted samples, scale √area). 0 for an
    isometry; the usual measure of how far a correspondence is from preserving distances.

    The distances from the sources are computed once; those from their images once per new image
    (heat method, ``gisif.shapes.geodesics.GeodesicDistances``), so ranking maps that share images is cheap.

    Examples
    --------
    >>> from gisif.synthetic import creature
    >>> from gisif.shapes.geodesics import GeodesicDistances
    >>> c = creature(1)
    >>> mass = np.full(c.shape.n_vertices, 1.0 / c.shape.n_vertices)
    >>> distortion = GeodesicDistortion.sampled(GeodesicDistances(c.shape), mass, sources=5, targets=100)
    >>> distortion(c.perms[1]) < 1e-3 < distortion.random_map()
    True
    """

    def __init__(self, geodesics, scale: float, sources: np.ndarray, targets: np.ndarray, n: int, seed: int = 0):
        self.geodesics, self.scale = geodesics, float(scale)
        self.sources, self.targets = np.asarray(sources), np.asarray(targets)
        self.n, self.seed = n, seed
        self._from: dict[int, np.ndarray] = {}
        self.prepare(self.sources)
        self._base = np.array([self.distances(x)[self.targets] for x in self.sources])

    @classmethod
    def sampled(cls, geodesics, mass: np.ndarray, sources: int = 8, targets: int = 1000,
                seed: int = 0) -> GeodesicDistortion:
        """Over seeded area-weighted samples of ``sources`` and ``targets`` vertices, in units of √area."""
        return cls(geodesics, np.sqrt(mass.sum()), sample_vertices(mass, sources, seed + 1),
                   sample_vertices(mass, targets, seed + 2), len(mass), seed)

    def distances(self, vertex: int) -> np.ndarray:
        """Geodesic distances from ``vertex`` to every vertex (computed once)."""
        self.prepare([vertex])
        return self._from[int(vertex)]

    def prepare(self, vertices) -> None:
        """Compute the distances from those of ``vertices`` not done yet, together (``from_vertices``)."""
        new = sorted({int(v) for v in vertices} - set(self._from))
        self._from.update(zip(new, self.geodesics.from_vertices(new)))

    def __call__(self, T: np.ndarray) -> float:
        """The mean distortion of ``T``."""
        self.prepare(T[self.sources])
        images = T[self.targets]
        gaps = [np.abs(base - self.distances(T[x])[images]).mean() for x, base in zip(self.sources, self._base)]
        return float(np.mean(gaps) / self.scale)

    def random_map(self) -> float:
        """The distortion of a seeded random vertex map: what a map unrelated to the shape gives."""
        return self(np.random.default_rng(self.seed).integers(0, self.n, self.n))


def confidence(distortion: np.ndarray, random: float) -> np.ndarray:
    """``1 − distortion / random`` clipped to [0, 1]: 1 for an isometry, 0 for a map as distorting as a random one.

    Examples
    --------
    >>> confidence(np.array([0.0, 0.01, 0.5]), 0.2).tolist()
    [1.0, 0.95, 0.0]
    """
    return np.clip(1.0 - np.asarray(distortion, dtype=float) / max(random, 1e-300), 0.0, 1.0)


class DiffusionProbe:
    """Compares vertex maps by where they send a vertex sample, in diffusion coordinates.

    The coordinates are ``exp(−λ t / 2) φ(x)`` over the spectrum (``t = time·area``),
    whose distances are diffusion distances: intrinsic, so the two sheets of a
    thin slab are far apart although close in space. The sample is ``count`` seeded
    area-weighted vertices, or ``ids``. ``distance(a, b)`` is the mean
    distance between the images of the sample under ``a`` and ``b``, divided by the
    mean distance between random vertex pairs (about 1 for unrelated maps). On the
    exact synthetic shapes two distinct symmetries are at least 0.45 apart.

    Examples
    --------
    >>> import gisif
    >>> from gisif.synthetic import star
    >>> s = star(2)
    >>> probe = DiffusionProbe(gisif.analyze(s.shape, k=40).spectrum)
    >>> probe.distance(s.perms[0], s.perms[0]), probe.distance(s.perms[0], s.perms[1]) > 0.3
    (0.0, True)
    """

    def __init__(self, spectrum: Spectrum, time: float = 0.002, count: int = 100, seed: int = 0,
                 ids: np.ndarray | None = None):
        self.coordinates = spectrum.eigenvectors * np.exp(-0.5 * time * spectrum.area * spectrum.eigenvalues)
        self.ids = sample_vertices(spectrum.mass, count, seed) if ids is None else np.asarray(ids)
        rng = np.random.default_rng(seed)
        i, j = rng.integers(0, len(spectrum.mass), (2, 2000))
        self.scale = float(np.linalg.norm(self.coordinates[i] - self.coordinates[j], axis=1).mean())

    def distances(self, T: np.ndarray, maps: np.ndarray) -> np.ndarray:
        """``distance(T, m)`` for every row ``m`` of ``maps`` (0 where they agree on every sample vertex)."""
        same = (maps[:, self.ids] == T[self.ids]).all(axis=1)
        if same.any():  # exact maps: no need for coordinates
            return np.where(same, 0.0, np.inf)
        X = self.coordinates
        gaps = np.linalg.norm(X[maps[:, self.ids]] - X[T[self.ids]][None], axis=2)
        return gaps.mean(axis=1) / self.scale

    def distance(self, a: np.ndarray, b: np.ndarray) -> float:
        """Mean diffusion distance between the sample's images under ``a`` and ``b``, relative to random pairs."""
        return float(self.distances(a, b[None])[0])


def coverage(T: np.ndarray, mass: np.ndarray) -> float:
    """Area fraction of the vertices that are the image of some vertex (1 for a bijection).

    Examples
    --------
    >>> coverage(np.array([1, 1, 2]), np.ones(3))
    0.6666666666666666
    """
    hit = np.zeros(len(mass), dtype=bool)
    hit[T] = True
    return float(mass[hit].sum() / mass.sum())


def involution_share(T: np.ndarray) -> float:
    """Fraction of the vertices ``v`` with ``T(T(v)) = v`` (1 for an exact involution, such as a mirror).

    Examples
    --------
    >>> involution_share(np.array([1, 0, 0]))  # 2 ↦ 0 ↦ 1: not back
    0.6666666666666666
    """
    return float(np.mean(T[T] == np.arange(len(T))))


def torn_edges(T: np.ndarray, V: np.ndarray, edges: np.ndarray, radius: float) -> np.ndarray:
    """The edges ``(i, j)`` whose images ``T`` makes longer than themselves by more than ``radius`` (Euclidean): where
    the map tears (an isometry keeps every edge's length, whatever the mesh's resolution).

    Examples
    --------
    >>> V = np.array([[0.0, 0, 0], [1, 0, 0], [5, 0, 0]])
    >>> torn_edges(np.array([0, 2, 1]), V, np.array([[0, 1], [1, 2]]), radius=2.0).tolist()  # 0–1 becomes 0–5
    [[0, 1]]
    """
    image = np.linalg.norm(V[T[edges[:, 0]]] - V[T[edges[:, 1]]], axis=1)
    return edges[image - np.linalg.norm(V[edges[:, 0]] - V[edges[:, 1]], axis=1) > radius]


def map_signals(x, T: np.ndarray, params, distortion: GeodesicDistortion | None = None) -> dict:
    """Every ground-truth-free measure of a self-map ``T`` of ``x`` (a ``SymmetryInput``) under ``params``
    (``MirrorParams``: ``fixed_band``, ``sources``, ``seed``), as a dict of floats: ``orientation`` (NaN on a point
    cloud), ``distortion`` (``GeodesicDistortion``), ``coverage``, ``fixed`` (``fixed_fraction``), ``involution``
    (``involution_share``), ``tear`` (share of edges ``torn_edges`` at 0.1·√area; NaN on a
    point cloud) and ``residual`` (``eigenspace_residual`` of
    the first 30 eigenfunctions)."""
    from ...shapes.topology import directed_edges

    V, mass, band = x.shape.V, x.spectrum.mass, params.fixed_band * x.scale
    distortion = distortion or GeodesicDistortion.sampled(x.geodesics, mass, params.sources, 1000, params.seed)
    signals = {"orientation": float("nan"), "distortion": distortion(T), "coverage": coverage(T, mass),
               "fixed": fixed_fraction(T, V, mass, band), "involution": involution_share(T),
               "tear": float("nan"),
               "residual": eigenspace_residual(x.spectrum, x.groups, T, 30)}
    if x.shape.F is not None:
        edges = directed_edges(x.shape.F)
        edges = edges[edges[:, 0] < edges[:, 1]]
        signals.update(orientation=map_orientation(T, V, x.shape.F),
                       tear=len(torn_edges(T, V, edges, 2 * band)) / len(edges))
    return signals
