"""Reading shapes and symmetry maps; writing meshes (through ``gisif.files``).

Meshes keep the file's vertex order (symmetry maps index it). OBJ, OFF and
STL are parsed in Python (libigl's native readers can crash or allocate
without bound on corrupt files); PLY is read with plyfile. Files are written as ``gisif.files`` stages them:
to a private temporary folder beside the target, renamed when complete, so an
interrupted run never leaves a half-written file.
"""

from __future__ import annotations

import io
import os
import warnings
from pathlib import Path

import numpy as np
import plyfile

from .. import checks
from ..checks import flag, instance
from ..errors import GisifWarning, InvalidShapeError, ShapeFileError
from ..files import claim, create, staged
from ..npz import write_npz
from .shape import Shape

MESH_SUFFIXES = (".obj", ".off", ".ply", ".stl")
POINT_SUFFIXES = (".xyz", ".txt", ".pts", ".npy")


def read_shape(path: str | os.PathLike, as_points: bool = False) -> Shape:
    """Read a triangle mesh or a point cloud, keeping the file's vertex order.

    OBJ, OFF and STL are parsed here in Python, so a corrupt, truncated or
    hostile file ends in a ``ShapeFileError`` naming the line, never in a crash
    of a native reader or a huge allocation; PLY is read with plyfile. Polygons
    with more than three corners are split into triangle fans.

    Parameters
    ----------
    path : path-like
        A mesh (``.obj``, ``.off``, ``.ply``, ``.stl``) or a point cloud (``.xyz``,
        ``.txt``, ``.pts``: ``x y z [nx ny nz]`` per line, ``#`` comments; ``.npy``:
        an (n, 3) or (n, 6) array; ``.ply`` without faces).
    as_points : bool
        Drop the faces of a mesh and treat its vertices as a point cloud.

    Returns
    -------
    Shape
        ``F`` is ``None`` for a point cloud.

    Raises
    ------
    ShapeFileError
        If the file is missing, unreadable, of an unknown format, corrupt, or holds no vertices.
    InvalidShapeError
        If the numbers are read but do not form a valid shape (NaN, face ids out of range).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from gisif.synthetic import sphere
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "sphere.obj"
    >>> write_mesh(p, sphere(2).shape)
    >>> read_shape(p).n_vertices
    162
    """
    path = checks.path(path, "path")
    as_points = flag(as_points, "as_points")
    _check_regular_file(path)
    suffix = path.suffix.lower()
    readers = {".obj": _read_obj, ".off": _read_off, ".stl": _read_stl, ".ply": _read_ply,
               ".xyz": _read_xyz, ".txt": _read_xyz, ".pts": _read_xyz, ".npy": _read_npy}
    if suffix not in readers:
        raise ShapeFileError(f"{path}: unknown format '{suffix}'; use one of "
                             f"{', '.join(MESH_SUFFIXES + POINT_SUFFIXES)}")
    normals = None
    try:
        V, F = readers[suffix](path)
        if V.ndim == 2 and V.shape[1] >= 6:
            V, normals = V[:, :3], V[:, 3:6]
    except (ShapeFileError, InvalidShapeError):
        raise
    except MemoryError as exc:
        raise ShapeFileError(f"{path}: too large to read into memory") from exc
    except Exception as exc:  # plyfile's and numpy's parse errors are untyped
        kind = suffix[1:].upper()
        raise ShapeFileError(f"{path}: could not be read as {kind} ({type(exc).__name__}: {exc})") from exc
    if len(V) == 0:
        raise ShapeFileError(f"{path}: no vertices found; is it a {suffix[1:].upper()} file?")
    if F is not None and len(F) == 0 and not as_points:
        warnings.warn(f"{path}: a mesh file without faces; analyzed as the point cloud of its {len(V)} vertices",
                      GisifWarning, stacklevel=2)
    if as_points:
        F = None
    return Shape(V, F if F is not None and len(F) else None, name=path.stem, normals=normals)


def _check_regular_file(path: Path) -> None:
    """Refuse a missing path, a folder, a FIFO or a device with a message that says which."""
    if path.is_file():
        return
    if path.is_dir():
        raise ShapeFileError(f"{path}: is a folder, not a shape file (gisif batch takes folders)")
    if path.exists():
        raise ShapeFileError(f"{path}: not a regular file (a FIFO, socket or device); pass a shape file")
    raise ShapeFileError(f"{path}: no such file")


def _read_xyz(path: Path):
    """Numeric rows ``x y z [nx ny nz ...]``; ``#`` comments; a first line holding only a count is skipped."""
    rows = [ln.split("#", 1)[0].replace(",", " ").split() for ln in _read_text(path).splitlines()]
    rows = [r for r in rows if r]
    if rows and len(rows[0]) == 1 and rows[0][0].isdigit():
        rows = rows[1:]
    widths = {len(r) for r in rows}
    if len(widths) > 1 or (widths and min(widths) < 3):
        raise ShapeFileError(f"{path}: every line needs the same number (at least 3) of values x y z [nx ny nz]")
    values = np.array([_floats(r, f"{path}, point {i}") for i, r in enumerate(rows)], dtype=np.float64)
    return values.reshape(len(rows), -1)[:, :6] if rows else np.empty((0, 3)), None


def _read_npy(path: Path):
    array = np.load(path, allow_pickle=False)
    if array.ndim != 2 or array.shape[1] not in (3, 6) or array.dtype.kind not in "iuf":
        raise ShapeFileError(f"{path}: expected an (n, 3) or (n, 6) array of real numbers, got {array.shape} "
                             f"{array.dtype}")
    return array.astype(np.float64), None


def _read_bytes(path: Path) -> bytes:
    data = path.read_bytes()
    if b"\x00" in data:
        raise ShapeFileError(f"{path}: binary data in a text format")
    return data


def _read_text(path: Path) -> str:
    data = _read_bytes(path)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError:
        return data.decode("latin-1")


def _floats(tokens: list[str], where: str) -> list[float]:
    try:
        return [float(t) for t in tokens]
    except ValueError:
        raise ShapeFileError(f"{where}: expected numbers, found {' '.join(tokens)[:60]!r}") from None


def _fan(corners: list[int]) -> list[list[int]]:
    return [[corners[0], corners[i], corners[i + 1]] for i in range(1, len(corners) - 1)]


def _token_arrays(vertex_tokens: list[bytes], face_tokens: list[bytes], corners: int = 3) -> tuple | None:
    """(V, F) from ``3·n`` coordinate tokens and ``(1 + corners)·m`` face tokens (count first), or None
    where they do not parse as numbers or a face is not a triangle (the line-by-line reader then decides)."""
    try:
        V = np.array(vertex_tokens, dtype=np.float64).reshape(-1, 3)
        F = np.array(face_tokens, dtype=np.int64).reshape(-1, 1 + corners)
    except ValueError:
        return None
    return (V, F[:, 1:]) if np.all(F[:, 0] == corners) else None


def _fast_off(data: bytes) -> tuple | None:
    """The plain OFF of triangles (no comments or colours), parsed by numpy in one pass (the faster:
    docs/experiments/implementation_choices.md)."""
    tokens = data.split()
    if b"#" in data or len(tokens) < 4 or tokens[0].upper() != b"OFF":
        return None
    try:
        n_vertices, n_faces = int(tokens[1]), int(tokens[2])
    except ValueError:
        return None
    if n_vertices < 0 or n_faces < 0 or len(tokens) != 4 + 3 * n_vertices + 4 * n_faces:
        return None
    return _token_arrays(tokens[4:4 + 3 * n_vertices], tokens[4 + 3 * n_vertices:])


def _fast_obj(data: bytes) -> tuple | None:
    """The plain OBJ of ``v x y z`` and triangle ``f a b c`` lines (ids may carry ``/vt/vn``): parsed by numpy."""
    lines = data.splitlines()
    vertices = [line for line in lines if line[:2] == b"v "]
    faces = [line for line in lines if line[:2] == b"f "]
    if any(line.lstrip()[:1] in (b"v", b"f") and line.lstrip()[1:2].isspace()
           for line in lines if line[:2] not in (b"v ", b"f ")):
        return None  # indented or tab-separated geometry: the line-by-line reader
    vertex_tokens = b" ".join(vertices).split()
    face_tokens = b" ".join(faces).split()
    if b"#" in b"".join(vertices + faces) or len(vertex_tokens) != 4 * len(vertices) \
            or len(face_tokens) != 4 * len(faces):
        return None
    coordinates = [t for i, t in enumerate(vertex_tokens) if i % 4]
    ids = [b"3" if i % 4 == 0 else t.split(b"/", 1)[0] for i, t in enumerate(face_tokens)]
    arrays = _token_arrays(coordinates, ids)
    if arrays is None or (len(arrays[1]) and arrays[1].min() < 1):
        return None  # negative (relative) ids: the line-by-line reader
    return arrays[0], arrays[1] - 1


def _read_obj(path: Path):
    fast = _fast_obj(_read_bytes(path))
    if fast is not None:
        return fast
    vertices, faces = [], []
    for number, line in enumerate(_read_text(path).splitlines(), 1):
        parts = line.split("#", 1)[0].split()
        if not parts:
            continue
        where = f"{path}, line {number}"
        if parts[0] == "v":
            xyz = _floats(parts[1:4], where)
            if len(xyz) != 3:
                raise ShapeFileError(f"{where}: a vertex needs 3 coordinates")
            vertices.append(xyz)
        elif parts[0] == "f":
            try:
                ids = [int(p.split("/", 1)[0]) for p in parts[1:]]
            except ValueError:
                raise ShapeFileError(f"{where}: bad face {line.strip()[:60]!r}") from None
            if len(ids) < 3:
                raise ShapeFileError(f"{where}: a face needs at least 3 vertices")
            count = len(vertices)
            faces += _fan([i - 1 if i > 0 else count + i for i in ids])  # negative ids count from the end
    return np.array(vertices, dtype=np.float64).reshape(-1, 3), np.array(faces, dtype=np.int64).reshape(-1, 3)


def _read_off(path: Path):
    fast = _fast_off(_read_bytes(path))
    if fast is not None:
        return fast
    lines = [ln.split("#", 1)[0].split() for ln in _read_text(path).splitlines()]
    lines = [ln for ln in lines if ln]
    if not lines or not lines[0][0].upper().endswith("OFF"):
        raise ShapeFileError(f"{path}: missing the OFF header")
    header = lines[0][1:] or (lines[1] if len(lines) > 1 else [])
    body = lines[1:] if lines[0][1:] else lines[2:]
    try:
        n_vertices, n_faces = int(header[0]), int(header[1])
    except (IndexError, ValueError):
        raise ShapeFileError(f"{path}: the OFF header needs vertex and face counts") from None
    if n_vertices < 0 or n_faces < 0 or n_vertices + n_faces > len(body):
        raise ShapeFileError(f"{path}: the header announces {n_vertices} vertices and {n_faces} faces but the "
                             f"file has {len(body)} data lines; it is truncated or corrupt")
    vertices = [_floats(ln[:3], f"{path}, vertex {i}") for i, ln in enumerate(body[:n_vertices])]
    if any(len(v) != 3 for v in vertices):
        raise ShapeFileError(f"{path}: a vertex line has fewer than 3 coordinates")
    faces = []
    for i, ln in enumerate(body[n_vertices:n_vertices + n_faces]):
        try:
            count = int(ln[0])
            ids = [int(t) for t in ln[1:1 + count]]
        except ValueError:
            raise ShapeFileError(f"{path}, face {i}: expected integers, found {' '.join(ln)[:60]!r}") from None
        if count < 3 or len(ids) != count:
            raise ShapeFileError(f"{path}, face {i}: expected {count} vertex ids (at least 3)")
        faces += _fan(ids)
    return np.array(vertices, dtype=np.float64).reshape(-1, 3), np.array(faces, dtype=np.int64).reshape(-1, 3)


def _read_stl(path: Path):
    data = path.read_bytes()
    binary_size = 84 + 50 * int.from_bytes(data[80:84], "little") if len(data) >= 84 else -1
    if binary_size == len(data):
        records = np.frombuffer(data, dtype=np.dtype([("normal", "<f4", 3), ("corners", "<f4", (3, 3)),
                                                      ("attribute", "<u2")]), offset=84)
        corners = records["corners"].astype(np.float64).reshape(-1, 3)
    else:
        if not data.lstrip()[:5].lower() == b"solid" or b"\x00" in data:
            announced = (f"its header announces {int.from_bytes(data[80:84], 'little')} triangles "
                         f"({binary_size} bytes), the file has {len(data)} bytes: truncated or damaged"
                         if binary_size > 0 else f"{len(data)} bytes, shorter than a binary STL header")
            raise ShapeFileError(f"{path}: neither binary STL ({announced}) nor ASCII STL")
        text = _read_text(path)
        rows = [ln.split()[1:4] for ln in text.splitlines() if ln.strip().lower().startswith("vertex")]
        corners = np.array([_floats(r, f"{path}, vertex {i}") for i, r in enumerate(rows)]).reshape(-1, 3)
        if len(corners) % 3:
            raise ShapeFileError(f"{path}: {len(corners)} vertices is not a whole number of triangles")
    # an STL is a triangle soup: weld exactly coincident corners back into a mesh
    V, inverse = np.unique(corners, axis=0, return_inverse=True)
    return V, inverse.reshape(-1, 3).astype(np.int64)


#: Longest PLY header read (comments included); a longer one is not a PLY file gisif reads.
MAX_PLY_HEADER = 16 * 2**20


def _ply_header(path: Path) -> bytes:
    """The header of a PLY file, up to ``end_header``, read line by line (at most ``MAX_PLY_HEADER`` bytes)."""
    lines, size = [], 0
    with open(path, "rb") as fh:
        while size <= MAX_PLY_HEADER:
            line = fh.readline(MAX_PLY_HEADER + 1 - size)
            lines.append(line)
            size += len(line)
            if not line or line.strip() == b"end_header" or not lines[0].startswith(b"ply"):
                break
    head = b"".join(lines)
    if not head.startswith(b"ply") or lines[-1].strip() != b"end_header":
        raise ShapeFileError(f"{path}: not a PLY file (no 'ply' ... 'end_header' header within "
                             f"{MAX_PLY_HEADER >> 20} MiB)")
    return head


def _check_ply_counts(path: Path) -> None:
    """Refuse a PLY header whose element counts cannot fit in the file, before anything is allocated."""
    needed, count = 0, 0
    for line in _ply_header(path).decode("latin-1").splitlines():
        words = line.split()
        if words[:1] == ["element"] and len(words) == 3 and words[2].isdigit():
            count = int(words[2])
        elif words[:1] == ["property"]:
            needed += count  # every property takes at least one byte per element
    if needed > path.stat().st_size:
        raise ShapeFileError(f"{path}: the header announces more data than the file holds; it is truncated or corrupt")


def _read_ply(path: Path):
    _check_ply_counts(path)
    ply = plyfile.PlyData.read(str(path))
    names = [e.name for e in ply.elements]
    if "vertex" not in names:
        raise ShapeFileError(f"{path}: no vertex element")
    vertex = ply["vertex"]
    V = np.column_stack([vertex["x"], vertex["y"], vertex["z"]]).astype(np.float64)
    if "face" not in names or ply["face"].count == 0:
        return V, None
    faces = ply["face"].data
    key = "vertex_indices" if "vertex_indices" in faces.dtype.names else "vertex_index"
    rows = faces[key]
    if any(np.any(np.asarray(row) != np.round(np.asarray(row, dtype=np.float64))) for row in rows):
        raise ShapeFileError(f"{path}: face vertex ids must be integers")
    triangles = [t for row in rows for t in _fan([int(i) for i in row])]
    return V, np.array(triangles, dtype=np.int64).reshape(-1, 3)


def read_vts(path: str | os.PathLike) -> np.ndarray:
    """Read a ``.vts`` vertex list (one 1-based vertex id per line) as 0-based ids.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "a.vts"
    >>> _ = p.write_text("1\\n3\\n")
    >>> read_vts(p).tolist()
    [0, 2]
    """
    path = Path(path)
    _check_regular_file(path)
    rows = [line.split("#", 1)[0].split() for line in _read_text(path).splitlines()]
    rows = [row for row in rows if row]
    if not rows or any(len(row) != 1 or not row[0].isdigit() for row in rows):
        raise ShapeFileError(f"{path}: expected one positive 1-based vertex id per line"
                             f"{'' if rows else ', found none'}")
    ids = np.array([int(row[0]) for row in rows], dtype=object)
    if (ids < 1).any() or (ids > np.iinfo(np.int64).max).any():
        raise ShapeFileError(f"{path}: expected one positive 1-based vertex id per line")
    return ids.astype(np.int64) - 1


def write_ply(path: Path, shape: Shape, properties: dict[str, np.ndarray] | None = None, atomic: bool = True) -> None:
    """Write the shape as binary little-endian PLY: double coordinates, the ``properties`` (one (n,) array each,
    written in its own dtype) per vertex, and the triangles.

    ``atomic=False`` writes a new file at ``path`` itself (a temporary path inside ``gisif.files.staged``).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from gisif.synthetic import sphere
    >>> s = sphere(1).shape
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "s.ply"
    >>> write_ply(p, s, {"height": s.V[:, 2].astype(np.float32)})
    >>> read_ply_fields(p)["height"].dtype
    dtype('float32')
    """
    columns = {"x": shape.V[:, 0], "y": shape.V[:, 1], "z": shape.V[:, 2], **(properties or {})}
    vertex = np.empty(shape.n_vertices, dtype=[(name, np.asarray(column).dtype.newbyteorder("<"))
                                               for name, column in columns.items()])
    for name, column in columns.items():
        vertex[name] = column
    elements = [plyfile.PlyElement.describe(vertex, "vertex")]
    blocks = [vertex]
    if shape.F is not None:
        face = np.empty(len(shape.F), dtype=[("count", "u1"), ("vertex_indices", "<i4", (3,))])
        face["count"], face["vertex_indices"] = 3, shape.F
        layout = np.empty(len(shape.F), dtype=[("vertex_indices", "<i4", (3,))])  # for the header only
        elements.append(plyfile.PlyElement.describe(layout, "face", len_types={"vertex_indices": "u1"}))
        blocks.append(face)
    header = plyfile.PlyData(elements, text=False, byte_order="<").header.encode("ascii") + b"\n"
    if not atomic:
        _write_blocks(Path(path), header, blocks)
        return
    with staged([path]) as (tmp,):
        _write_blocks(tmp, header, blocks)


def _write_blocks(path: Path, header: bytes, blocks: list[np.ndarray]) -> None:
    """A binary PLY: plyfile's header, then each element's packed records in one write (plyfile writes list
    properties face by face, slower: docs/experiments/implementation_choices.md)."""
    with create(path) as fh:
        fh.write(header)
        for block in blocks:
            fh.write(block.tobytes())


def read_ply_fields(path: str | os.PathLike) -> dict[str, np.ndarray]:
    """Read every vertex property of a PLY file except the coordinates."""
    vertex = plyfile.PlyData.read(str(path))["vertex"]
    return {p.name: np.asarray(vertex[p.name]) for p in vertex.properties if p.name not in ("x", "y", "z")}


def write_mesh(path: Path, shape: Shape, atomic: bool = True, force: bool = False) -> None:
    """Write a mesh as OFF, OBJ or PLY (a point cloud as PLY) with full float precision, atomically.

    Full precision keeps exact symmetries exact after a round trip. An existing file is replaced only with
    ``force`` (``OutputExistsError`` otherwise, as ``write_analysis``). ``atomic=False`` writes a new
    file at ``path`` itself (a temporary path inside ``gisif.files.staged``).

    Examples
    --------
    >>> import tempfile
    >>> from gisif.synthetic import star
    >>> path = Path(tempfile.mkdtemp()) / "star.obj"
    >>> write_mesh(path, star(1).shape)
    >>> bool(np.array_equal(read_shape(path).V, star(1).shape.V))
    True
    """
    path = checks.path(path, "path")
    instance(shape, Shape, "shape", "a gisif Shape")
    check_mesh_path(path, shape.is_point_cloud)
    if flag(atomic, "atomic"):
        with claim([path], flag(force, "force")):
            _write_mesh(path, shape, atomic=True)
    else:
        _write_mesh(path, shape, atomic=False)


def check_mesh_path(path: Path, point_cloud: bool = False) -> Path:
    """``path`` if ``write_mesh`` can write a mesh (a ``point_cloud``) there: ``.off``, ``.obj`` or ``.ply``
    (``.ply`` only for a point cloud); ``ShapeFileError`` naming it otherwise, before anything is claimed or staged.

    Examples
    --------
    >>> check_mesh_path(Path("s.xyz"))
    Traceback (most recent call last):
    ...
    gisif.errors.ShapeFileError: s.xyz: can write .off, .obj or .ply, not '.xyz'
    """
    suffix = path.suffix.lower()
    if suffix not in WRITE_SUFFIXES:
        raise ShapeFileError(f"{path}: can write {', '.join(WRITE_SUFFIXES[:-1])} or {WRITE_SUFFIXES[-1]}, "
                             f"not '{suffix}'")
    if point_cloud and suffix != ".ply":
        raise ShapeFileError(f"{path}: a point cloud is written as .ply")
    return path


#: What ``write_mesh`` writes.
WRITE_SUFFIXES = (".off", ".obj", ".ply")


def _write_mesh(path: Path, shape: Shape, atomic: bool) -> None:
    suffix = path.suffix.lower()
    if suffix == ".ply":
        write_ply(path, shape, {}, atomic=atomic)
        return
    if atomic:
        with staged([path]) as (tmp,):
            _write_mesh(tmp, shape, atomic=False)
        return
    with io.TextIOWrapper(create(path)) as fh:
        if suffix == ".off":
            fh.write(f"OFF\n{shape.n_vertices} {len(shape.F)} 0\n")
            np.savetxt(fh, shape.V, fmt="%.17g")
            np.savetxt(fh, np.column_stack([np.full(len(shape.F), 3), shape.F]), fmt="%d")
        else:
            np.savetxt(fh, shape.V, fmt="v %.17g %.17g %.17g")
            np.savetxt(fh, shape.F + 1, fmt="f %d %d %d")


def write_symmetry(path: Path, perms: np.ndarray, matrices: np.ndarray, names: list[str], atomic: bool = True) -> None:
    """Write a symmetry sidecar ``.symmetry.npz``: ``perms`` (|G|, n), ``matrices`` (|G|, 3, 3), ``names``."""
    write_npz(path, {"perms": perms.astype(np.int32), "matrices": matrices, "names": np.array(names)},
              atomic=atomic, compressed=True)


def _permutations_problem(perms: np.ndarray) -> str:
    """Why the rows of ``perms`` are not distinct permutations, or ``""``."""
    ordered = np.sort(perms, axis=1)
    bad = np.flatnonzero(~(ordered == np.arange(perms.shape[1])).all(axis=1))
    if len(bad):
        return f"map {bad[0]} is not a permutation (it sends two vertices to one)"
    if len(np.unique(perms, axis=0)) != len(perms):
        return "it lists a map twice"
    return ""


def symmetry_problem(perms: np.ndarray, matrices: np.ndarray, shape) -> str:
    """Why the maps ``perms`` (|G|, n) are not exact symmetries of ``shape`` given by ``matrices``, or ``""``.

    Each map must move every vertex to its image under its matrix (``V[p] = V Mᵀ`` to 1e-6 of the shape's
    size) and, for a mesh, send every face to a face.

    Examples
    --------
    >>> from gisif.synthetic import star
    >>> s = star(1)
    >>> symmetry_problem(s.perms, s.matrices, s.shape)
    ''
    >>> symmetry_problem(s.perms[:, ::-1], s.matrices, s.shape)
    'map 0 does not move the vertices as its matrix does'
    """
    V = shape.V
    tolerance = 1e-6 * shape.diameter
    faces = None if shape.F is None else np.unique(np.sort(shape.F, axis=1), axis=0)
    for g, (perm, matrix) in enumerate(zip(perms, matrices)):
        if np.abs(V[perm] - V @ matrix.T).max() > tolerance:
            return f"map {g} does not move the vertices as its matrix does"
        if faces is not None and not np.array_equal(np.unique(np.sort(perm[shape.F], axis=1), axis=0), faces):
            return f"map {g} does not send the faces onto faces"
    return ""


def read_symmetry(path: str | os.PathLike, n: int | None = None, shape=None) -> dict[str, np.ndarray]:
    """Read a ``.symmetry.npz`` sidecar as ``{"perms", "matrices", "names"}``, checked.

    ``perms`` must be an integer (|G|, n) array of distinct permutations of ``0..n-1`` whose first row is the
    identity (every group holds it; sidecars list it first), ``matrices`` (|G|, 3, 3) finite. With ``shape``
    (a ``Shape`` of ``n`` vertices, or scaled by any factor) each map must also be what it describes: a
    symmetry of that shape (``symmetry_problem``).

    Raises
    ------
    ShapeFileError
        If the file is not such a sidecar, or its maps are not maps of an ``n``-vertex shape.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "s.symmetry.npz"
    >>> write_symmetry(p, np.array([[0, 1, 2], [2, 1, 0]]), np.stack([np.eye(3)] * 2), ["e", "m"])
    >>> read_symmetry(p, 3)["perms"].tolist()
    [[0, 1, 2], [2, 1, 0]]
    >>> read_symmetry(p, 4)
    Traceback (most recent call last):
    ...
    gisif.errors.ShapeFileError: ...s.symmetry.npz: its maps are of 3 vertices, the shape has 4
    """
    from ..npz import npz_headers, read_npz

    path = Path(path)
    perms_shape = npz_headers(path).get("perms", ((),))[0]
    if n is not None and len(perms_shape) == 2 and perms_shape[1] != n:
        raise ShapeFileError(f"{path}: its maps are of {perms_shape[1]} vertices, the shape has {n}")
    data = read_npz(path, {"perms": ("g", n), "matrices": ("g", 3, 3), "names": ("g",)})
    perms = data["perms"]
    problem = ""
    if perms.shape[0] == 0 or perms.shape[1] == 0:
        problem = "holds no maps"
    elif not np.issubdtype(perms.dtype, np.integer):
        problem = f"perms are {perms.dtype}, not integer vertex ids"
    elif perms.min() < 0 or perms.max() >= perms.shape[1]:
        problem = f"perms hold ids outside 0..{perms.shape[1] - 1}"
    elif not np.array_equal(perms[0], np.arange(perms.shape[1])):
        problem = "its first map is not the identity"
    elif not np.isfinite(data["matrices"]).all():
        problem = "matrices are not finite"
    else:
        problem = _permutations_problem(perms)
        if not problem and shape is not None:
            problem = symmetry_problem(perms, data["matrices"], shape)
    if problem:
        raise ShapeFileError(f"{path}: not a symmetry sidecar of {perms.shape[1]} vertices: {problem}")
    return {**data, "perms": perms.astype(np.int64)}
