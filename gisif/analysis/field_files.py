"""Field meshes: a shape with per-vertex fields, for mesh viewers (MeshLab, ParaView).

The PLY holds one float property per field column (``gisif_000`` …) and the field a viewer shows first as
``quality`` and vertex colours (MeshLab's importer loads only those, ParaView's PLY reader only the colours);
the VTU one point-data array per field kind, whose components ParaView lists.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..files import staged
from ..shapes.io import write_ply
from ..shapes.shape import Shape


def field_columns(fields: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """One (n,) column per name: a field of shape (n, c) becomes ``name_000`` … ``name_{c-1}``.

    Examples
    --------
    >>> list(field_columns({"h": np.zeros(4), "gisif": np.zeros((4, 2))}))
    ['h', 'gisif_000', 'gisif_001']
    """
    columns = {}
    for name, arr in fields.items():
        arr = np.asarray(arr, dtype=np.float64)
        if arr.ndim == 1:
            columns[name] = arr
            continue
        width = max(3, len(str(arr.shape[1] - 1)))
        columns.update({f"{name}_{c:0{width}d}": arr[:, c] for c in range(arr.shape[1])})
    return columns


def jet(values: np.ndarray) -> np.ndarray:
    """(n, 3) RGB bytes of ``values`` through the jet colour map (blue-green-red), scaled to their range.

    Examples
    --------
    >>> jet(np.array([0.0, 0.5, 1.0])).tolist()
    [[0, 0, 128], [128, 255, 128], [128, 0, 0]]
    """
    lo, hi = float(values.min()), float(values.max())
    t = (values - lo) / (hi - lo) if hi > lo else np.zeros_like(values, dtype=np.float64)
    rgb = np.clip(1.5 - np.abs(4 * t[:, None] - np.array([3.0, 2.0, 1.0])), 0, 1)
    return np.rint(255 * rgb).astype(np.uint8)


def write_fields_ply(path: Path, shape: Shape, fields: dict[str, np.ndarray], quality: np.ndarray | None = None,
                     float32: bool = False, atomic: bool = True) -> None:
    """Write the shape as binary PLY with one float vertex property per field column.

    A field of shape (n,) becomes property ``name``; one of shape (n, c) becomes ``name_000`` … ``name_{c-1}``
    (``field_columns``). ``quality`` (n,), the field a viewer should show, is also written as the property
    ``quality`` and as vertex colours ``red green blue`` (``jet``). ``float32`` stores the fields in single
    precision (the coordinates stay double). ``atomic=False`` writes a new file at ``path`` itself.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from gisif.shapes.io import read_ply_fields
    >>> from gisif.synthetic import sphere
    >>> s = sphere(1).shape
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "s.ply"
    >>> write_fields_ply(p, s, {"height": s.V[:, 2]}, quality=s.V[:, 2])
    >>> sorted(read_ply_fields(p))
    ['blue', 'green', 'height', 'quality', 'red']
    """
    kind = np.float32 if float32 else np.float64
    properties = {}
    if quality is not None:
        properties["quality"] = np.asarray(quality, dtype=np.float32)
        properties.update(zip(("red", "green", "blue"), jet(np.asarray(quality, dtype=np.float64)).T))
    properties.update({name: column.astype(kind) for name, column in field_columns(fields).items()})
    write_ply(path, shape, properties, atomic=atomic)


def write_fields_vtu(path: Path, shape: Shape, fields: dict[str, np.ndarray], atomic: bool = True,
              float32: bool = False) -> None:
    """Write the shape as a VTK unstructured grid (``.vtu``, meshio) with one point-data array per field.

    A field of shape (n, c) is one array of c components (``gisif``, ``sfe``), from which ParaView's colouring
    menu picks a component (or the magnitude); an (n,) field is a scalar array. A point cloud is written as
    vertex cells. ``atomic=False`` writes at ``path`` itself.

    Examples
    --------
    >>> import tempfile, pathlib, meshio
    >>> from gisif.synthetic import sphere
    >>> s = sphere(1).shape
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "s.vtu"
    >>> write_fields_vtu(p, s, {"xy": s.V[:, :2], "z": s.V[:, 2]})
    >>> {name: array.shape for name, array in meshio.read(p).point_data.items()}
    {'xy': (42, 2), 'z': (42,)}
    """
    import meshio

    if not atomic:
        cells = [("vertex", np.arange(shape.n_vertices)[:, None])] if shape.F is None else [("triangle", shape.F)]
        kind = np.float32 if float32 else np.float64
        data = {name: np.asarray(field, dtype=kind) for name, field in fields.items()}
        meshio.Mesh(shape.V, cells, point_data=data).write(str(path), file_format="vtu")
        return
    with staged([path]) as (tmp,):
        write_fields_vtu(tmp, shape, fields, atomic=False, float32=float32)
