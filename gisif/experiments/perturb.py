"""Perturbations for robustness experiments; each returns the new shape and a map back to the original.

The map ``back`` has one entry per vertex of the new shape: the id of the original
vertex it corresponds to (identity for noise, nearest original vertex otherwise),
so fields can be compared as ``f_new`` against ``f_original[back]``.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from ..errors import InvalidShapeError, ParameterError, require
from ..shapes.shape import Shape


def mean_edge_length(shape: Shape) -> float:
    """Mean length of the mesh's edges (each interior edge counted twice)."""
    V, F = shape.V, shape.F
    return float(np.linalg.norm(V[F] - V[np.roll(F, 1, axis=1)], axis=2).mean())


def gaussian_noise(shape: Shape, fraction: float, seed: int = 0,
                   direction: str = "normal") -> tuple[Shape, np.ndarray]:
    """Move every vertex by Gaussian noise of standard deviation ``fraction`` × mean edge length.

    ``direction="normal"`` (default) displaces along the vertex normals, which
    roughens the surface as in the paper's Figure 6; ``"isotropic"`` adds 3-D noise,
    which also shears the triangles.

    Examples
    --------
    >>> from gisif.synthetic import sphere
    >>> s = sphere(2).shape
    >>> noisy, back = gaussian_noise(s, 0.2, seed=1)
    >>> noisy.n_vertices == s.n_vertices and bool((back == np.arange(s.n_vertices)).all())
    True
    """
    import igl

    if fraction < 0:
        raise ParameterError(f"noise must be >= 0, got {fraction}")
    if direction not in ("normal", "isotropic"):
        raise ParameterError(f"noise direction is 'normal' or 'isotropic', got '{direction}'")
    rng = np.random.default_rng(seed)
    sigma = fraction * mean_edge_length(shape)
    if direction == "normal":
        normals = igl.per_vertex_normals(shape.V, shape.F)
        V = shape.V + normals * rng.normal(scale=sigma, size=(shape.n_vertices, 1))
    else:
        V = shape.V + rng.normal(scale=sigma, size=shape.V.shape)
    return Shape(V, shape.F, f"{shape.name}_noise{fraction:g}"), np.arange(shape.n_vertices)


def _meshlab():
    """pymeshlab (the perturb extra)."""
    return require("pymeshlab", "perturb", "gisif.experiments.perturb")


def _pymeshlab(shape: Shape, name: str, apply) -> tuple[Shape, np.ndarray]:
    pymeshlab = _meshlab()
    meshes = pymeshlab.MeshSet()
    meshes.add_mesh(pymeshlab.Mesh(shape.V, shape.F))
    apply(meshes)
    mesh = meshes.current_mesh()
    new = _valid(Shape(mesh.vertex_matrix(), mesh.face_matrix(), name))
    return new, cKDTree(shape.V).query(new.V)[1]


def _valid(shape: Shape) -> Shape:
    """Repair what a pymeshlab filter may leave (non-manifold edges) and keep the largest component."""
    from ..shapes.repair import repair
    from ..shapes.topology import mesh_components
    from ..shapes.validation import validate

    if any(f.severity == "error" for f in validate(shape)):
        shape, _ = repair(shape)
        parts = mesh_components(shape)
        if len(parts) > 1:
            shape = shape.subset(parts[0])
        shape = Shape(shape.V, shape.F, shape.name)  # ids refer to the filter's output, not the input
    return shape


def remesh(shape: Shape, edge_length: float | None = None, iterations: int = 10) -> tuple[Shape, np.ndarray]:
    """Isotropic remeshing (pymeshlab) to ``edge_length`` (default: the mesh's mean edge length)."""
    target = mean_edge_length(shape) if edge_length is None else edge_length
    return _pymeshlab(shape, f"{shape.name}_remeshed", lambda ms: ms.meshing_isotropic_explicit_remeshing(
        iterations=iterations, targetlen=_meshlab().PureValue(target)))


def decimate(shape: Shape, fraction: float) -> tuple[Shape, np.ndarray]:
    """Quadric edge-collapse decimation (pymeshlab) to ``fraction`` of the faces, topology preserved."""
    if not 0 < fraction < 1:
        raise ParameterError(f"fraction = {fraction} must lie in (0, 1) (the fraction of faces kept)")
    return _pymeshlab(shape, f"{shape.name}_decimated", lambda ms: ms.meshing_decimation_quadric_edge_collapse(
        targetperc=fraction, preservetopology=True, preservenormal=True))


def sample_points(shape: Shape, count: int, seed: int = 0) -> tuple[Shape, np.ndarray]:
    """``count`` points sampled uniformly by area (libigl), as a point cloud."""
    import igl

    _, _, P = igl.random_points_on_mesh(count, shape.V, shape.F, seed)
    cloud = Shape(P, None, f"{shape.name}_points")
    return cloud, cKDTree(shape.V).query(P)[1]


def closest_distant_pair(shape: Shape, separation: float = 0.3, sources: int = 150,
                         seed: int = 0) -> tuple[int, int, float]:
    """Two vertices that are close in space but far apart on the surface (a hand and a thigh).

    Among ``sources`` sampled vertices and all vertices farther than
    ``separation`` × diameter from them along the surface (heat-method geodesics),
    the pair with the smallest Euclidean distance; returns ``(i, j, distance)``.
    """
    from ..shapes.geodesics import GeodesicDistances

    geodesics = GeodesicDistances(shape)
    rng = np.random.default_rng(seed)
    best = (0, 0, np.inf)
    for i in rng.choice(shape.n_vertices, size=min(sources, shape.n_vertices), replace=False):
        euclidean = np.linalg.norm(shape.V - shape.V[i], axis=1)
        euclidean[geodesics.from_vertex(i) < separation * shape.diameter] = np.inf
        j = int(np.argmin(euclidean))
        if euclidean[j] < best[2]:
            best = (int(i), j, float(euclidean[j]))
    return best


def glue(shape: Shape, radius: float = 0.08, seed: int = 0) -> tuple[Shape, np.ndarray]:
    """Topological noise: make two geodesically distant parts touch and fuse them (paper Figure 8).

    The closest spatially-near, geodesically-far pair (``closest_distant_pair``,
    e.g. a hand and a thigh) is brought into contact by moving the surface within
    geodesic distance ``radius`` × diameter of the first vertex towards the second
    (smooth fall-off), then the shape is alpha-wrapped (pymeshlab; alpha = mean
    edge length, offset = 0.3 × mean edge length), which fuses the touching parts
    and changes the genus while leaving the rest of the surface where it was. The
    map back is the nearest original vertex.
    """
    from ..shapes.geodesics import GeodesicDistances

    i, j, gap = closest_distant_pair(shape, seed=seed)
    edge = mean_edge_length(shape)
    distance = GeodesicDistances(shape).from_vertex(i)
    reach = radius * shape.diameter
    weight = np.clip(1 - (distance / reach) ** 2, 0, None) ** 2
    direction = shape.V[j] - shape.V[i]
    step = direction * (1 - 0.2 * edge / max(np.linalg.norm(direction), 1e-300))
    moved = Shape(shape.V + weight[:, None] * step, shape.F, shape.name)
    glued, _ = _pymeshlab(moved, f"{shape.name}_glued", lambda ms: ms.generate_alpha_wrap(
        alpha=_meshlab().PureValue(edge), offset=_meshlab().PureValue(0.3 * edge)))
    return glued, cKDTree(shape.V).query(glued.V)[1]


def bridge(shape: Shape, seed: int = 0) -> tuple[Shape, np.ndarray]:
    """Topological noise without moving the surface: a thin tube between two close, distant parts.

    The closest spatially-near, geodesically-far pair (``closest_distant_pair``,
    e.g. a hand and a thigh) gets a hole each (the faces around the vertex and its
    one-ring), and the two boundary loops are joined by a tube with one ring of
    vertices per mean edge length of the gap. Every other vertex keeps its position
    and id order, so the genus grows by one and nothing else changes. The map back
    is the nearest original vertex.

    Examples
    --------
    >>> from gisif.synthetic import sphere
    >>> from gisif.shapes.shape import euler_characteristic
    >>> s = sphere(3).shape
    >>> tube, back = bridge(Shape(s.V * [1.0, 1.0, 0.3], s.F, "flat"))  # a flat disc: top and bottom are close
    >>> euler_characteristic(s), euler_characteristic(tube)
    (2, 0)
    """
    i, j, gap = closest_distant_pair(shape, seed=seed)
    faces = shape.F[~np.isin(shape.F, _disc(shape, i) + _disc(shape, j)).any(axis=1)]
    loops = _boundary_loops(faces)
    if len(loops) != 2:
        raise InvalidShapeError(f"{shape.name}: the holes around vertices {i} and {j} do not have one boundary "
                                "loop each; the mesh is too coarse there for a bridge")
    near_i = int(np.argmin([np.linalg.norm(shape.V[loop] - shape.V[i], axis=1).min() for loop in loops]))
    first, last = loops[near_i], loops[1 - near_i]
    last = _aligned(shape.V, first, last[::-1])  # the same turning sense along the tube
    rings = max(0, int(round(gap / mean_edge_length(shape))) - 1)
    V = [shape.V]
    previous, count = first, shape.n_vertices
    new_faces = [faces]
    for r in range(1, rings + 1):
        ring = np.arange(count, count + len(first))
        V.append((1 - r / (rings + 1)) * shape.V[first] + r / (rings + 1) * _resampled(shape.V, last, len(first)))
        new_faces.append(_band(previous, ring, np.vstack(V)))
        previous, count = ring, count + len(first)
    points = np.vstack(V)
    new_faces.append(_band(previous, last, points))
    F = np.vstack(new_faces)
    used = np.unique(F)
    ids = np.full(len(points), -1)
    ids[used] = np.arange(len(used))
    result = Shape(points[used], ids[F], f"{shape.name}_bridged")
    return result, cKDTree(shape.V).query(result.V)[1]


def _disc(shape: Shape, vertex: int) -> list[int]:
    """The vertex and its one-ring neighbours."""
    around = np.unique(shape.F[(shape.F == vertex).any(axis=1)])
    return around.tolist()


def _boundary_loops(F: np.ndarray) -> list[np.ndarray]:
    """Boundary loops of a face list, each in the direction of its faces' half-edges."""
    half = np.vstack([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]])
    inner = {(int(a), int(b)) for a, b in half}
    following = {int(a): int(b) for a, b in half if (int(b), int(a)) not in inner}
    loops = []
    while following:
        start = next(iter(following))
        loop = [start]
        while (nxt := following.pop(loop[-1])) != start:
            loop.append(nxt)
        loops.append(np.array(loop))
    return loops


def _aligned(V: np.ndarray, reference: np.ndarray, loop: np.ndarray) -> np.ndarray:
    """``loop`` rotated to start at its vertex nearest the first vertex of ``reference``."""
    return np.roll(loop, -int(np.argmin(np.linalg.norm(V[loop] - V[reference[0]], axis=1))))


def _arc_fractions(V: np.ndarray, loop: np.ndarray) -> np.ndarray:
    """(len + 1,) cumulative arc length along the closed polyline ``V[loop]``, from 0 to 1."""
    points = np.vstack([V[loop], V[loop[:1]]])
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))])
    return arc / arc[-1]


def _resampled(V: np.ndarray, loop: np.ndarray, count: int) -> np.ndarray:
    """``count`` points evenly spaced by arc length along the closed polyline ``V[loop]``."""
    points = np.vstack([V[loop], V[loop[:1]]])
    at = np.arange(count) / count
    return np.column_stack([np.interp(at, _arc_fractions(V, loop), points[:, d]) for d in range(3)])


def _band(a: np.ndarray, b: np.ndarray, V: np.ndarray) -> np.ndarray:
    """Triangles joining two loops that start opposite each other and turn the same way.

    Advances on the loop that is behind in arc-length fraction, so the rungs stay
    short however long the tube is. ``a`` runs along its faces' half-edges; the
    band's faces hold them reversed.
    """
    faces, k, s, n, m = [], 0, 0, len(a), len(b)
    along_a, along_b = _arc_fractions(V, a), _arc_fractions(V, b)
    while k < n or s < m:
        if k < n and (s == m or along_a[k + 1] <= along_b[s + 1]):
            faces.append([a[(k + 1) % n], a[k % n], b[s % m]])
            k += 1
        else:
            faces.append([b[s % m], b[(s + 1) % m], a[k % n]])
            s += 1
    return np.array(faces)
