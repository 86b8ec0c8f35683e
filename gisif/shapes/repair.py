"""Repair of common mesh defects with pymeshlab, keeping a map back to the input's vertex ids."""

from __future__ import annotations

import numpy as np

from ..errors import InvalidShapeError, require
from .shape import Shape, scale_exponent
from .validation import validate

#: pymeshlab filters applied in order, with what each one fixes.
STEPS = (
    ("meshing_remove_duplicate_vertices", "merged duplicate vertices"),
    ("meshing_remove_duplicate_faces", "removed duplicate faces"),
    ("meshing_remove_null_faces", "removed zero-area faces"),
    ("meshing_repair_non_manifold_edges", "removed faces at non-manifold edges"),
    ("meshing_repair_non_manifold_vertices", "split non-manifold vertices"),
    ("meshing_remove_unreferenced_vertices", "removed unreferenced vertices"),
)


def repair(shape: Shape) -> tuple[Shape, dict]:
    """Fix non-manifold edges and vertices, duplicate and degenerate faces, duplicate and unreferenced vertices.

    Parameters
    ----------
    shape : Shape
        A triangle mesh; it is not modified.

    Returns
    -------
    repaired : Shape
        With ``source_ids``: for each vertex, the id of the input vertex it came from.
    report : dict
        ``steps``: per filter, how many vertices and faces it changed;
        ``before`` and ``after``: the validation findings (code → count).

    Raises
    ------
    InvalidShapeError
        If nothing of the mesh is left.

    Examples
    --------
    >>> import numpy as np
    >>> from gisif.synthetic import sphere
    >>> s = sphere(1).shape
    >>> doubled = Shape(s.V, np.vstack([s.F, s.F[:1]]))
    >>> fixed, report = repair(doubled)
    >>> len(fixed.F) == len(s.F), report["after"]
    (True, {})
    """
    if shape.is_point_cloud:
        raise InvalidShapeError(f"{shape.name}: a point cloud has no faces to repair")
    origin = np.arange(shape.n_vertices) if shape.source_ids is None else shape.source_ids
    pymeshlab = require("pymeshlab", "perturb", "gisif.shapes.repair")
    meshes = pymeshlab.MeshSet()
    exponent = scale_exponent(shape.V)  # MeshLab's thresholds are absolute: repair at unit scale
    meshes.add_mesh(pymeshlab.Mesh(np.ldexp(shape.V, -exponent), shape.F, v_scalar_array=origin.astype(np.float64)))
    steps = []
    for filter_name, what in STEPS:
        before = meshes.current_mesh()
        nv, nf = before.vertex_number(), before.face_number()
        getattr(meshes, filter_name)()
        after = meshes.current_mesh()
        if (after.vertex_number(), after.face_number()) != (nv, nf):
            steps.append({"filter": filter_name, "what": what, "vertices": after.vertex_number() - nv,
                          "faces": after.face_number() - nf})
    mesh = meshes.current_mesh()
    if mesh.face_number() == 0:
        raise InvalidShapeError(f"{shape.name}: nothing is left after repair; the mesh has no valid faces")
    ids = np.rint(mesh.vertex_scalar_array()).astype(np.int64)
    fixed = Shape(np.ldexp(mesh.vertex_matrix(), exponent), mesh.face_matrix(), shape.name, source_ids=ids)
    report = {
        "steps": steps,
        "before": _counts(validate(shape)),
        "after": _counts(validate(fixed)),
        "vertices": [shape.n_vertices, fixed.n_vertices],
        "faces": [len(shape.F), len(fixed.F)],
    }
    return fixed, report


def _counts(findings) -> dict:
    return {f.code: f.count for f in findings}
