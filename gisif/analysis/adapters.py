"""To and from the field's mesh objects: trimesh's ``Trimesh`` / ``PointCloud`` and pyFM's ``TriMesh``.

Vertex order is kept both ways (trimesh with ``process=False``), so ids, fields and maps carry over.
``to_pyfm`` of an ``Analysis`` hands pyFM gisif's operator and spectrum, so that its functional
maps need no second eigensolve. trimesh and pyFM (the ``pyfmaps`` distribution) are not dependencies of
gisif: these functions import them when called.
"""

from __future__ import annotations

import importlib
from pathlib import PurePath

from ..errors import MissingExtraError, ParameterError, named
from ..checks import file_stem
from ..shapes.shape import Shape, as_shape
from ..spectral.operators import stiffness_and_mass
from .result import Analysis


def _module(name: str, distribution: str, what: str):
    """Import ``name`` or say which distribution ``what`` needs (``MissingExtraError``)."""
    try:
        return importlib.import_module(name)
    except ImportError:
        raise MissingExtraError(f"{what} needs {distribution}: pip install {distribution}") from None


def _shape_of(value, argument: str) -> Shape:
    """The shape of a ``Shape`` or an ``Analysis``."""
    if isinstance(value, Analysis):
        return value.shape
    if isinstance(value, Shape):
        return value
    raise ParameterError(f"{named(argument)} = {type(value).__name__} must be a gisif Shape or Analysis")


def from_trimesh(mesh, name: str | None = None) -> Shape:
    """A ``Shape`` of a ``trimesh.Trimesh`` (its vertices and faces, in order) or a ``trimesh.PointCloud``.

    Parameters
    ----------
    mesh : trimesh.Trimesh or trimesh.PointCloud
    name : str, optional
        By default the stem of the file the mesh was loaded from (``metadata["file_name"]`` or
        ``metadata["file_path"]``, which trimesh's loaders set), else its ``metadata["name"]`` (``to_trimesh``
        sets it) when that is a file stem (``gisif.shapes.shape.file_stem``: a name from a file's content never
        becomes a path), else ``"shape"``.

    Examples
    --------
    >>> import trimesh
    >>> from_trimesh(trimesh.creation.icosphere(2), "ball")
    <gisif.Shape(name='ball', V.shape=(162, 3), F.shape=(320, 3))>
    """
    trimesh = _module("trimesh", "trimesh", "from_trimesh")
    if not isinstance(mesh, (trimesh.Trimesh, trimesh.PointCloud)):
        raise ParameterError(f"{named('mesh')} = {type(mesh).__name__} must be a trimesh.Trimesh or "
                             f"trimesh.PointCloud (a "
                             "Scene holds several: pass scene.to_mesh())")
    if name is None:
        name = _name_of(mesh.metadata)
    faces = mesh.faces if isinstance(mesh, trimesh.Trimesh) else None
    return as_shape(mesh.vertices, faces, name)


def _name_of(metadata: dict) -> str:
    """A trimesh's name for gisif: its file's stem, else a ``name`` that is a file stem, else ``"shape"``.

    Examples
    --------
    >>> _name_of({"file_path": "/data/cat0.off", "name": "../../x"}), _name_of({"name": "../../x"})
    ('cat0', 'shape')
    """
    for key in ("file_name", "file_path"):
        if metadata.get(key):
            stem = PurePath(str(metadata[key])).stem
            if stem not in ("", ".", ".."):
                return stem
    name = metadata.get("name")
    try:
        return file_stem(name)
    except ParameterError:
        return "shape"


def to_trimesh(shape):
    """A ``trimesh.Trimesh`` of a mesh (``process=False``: vertices and faces kept as they are) or a
    ``trimesh.PointCloud`` of a point cloud; ``shape`` is a ``Shape`` or an ``Analysis``.

    Examples
    --------
    >>> from gisif.synthetic import star
    >>> mesh = to_trimesh(star(1).shape)
    >>> mesh.vertices.shape, bool(mesh.is_watertight)
    ((182, 3), True)
    """
    trimesh = _module("trimesh", "trimesh", "to_trimesh")
    shape = _shape_of(shape, "shape")
    if shape.is_point_cloud:
        return trimesh.PointCloud(shape.V.copy())
    return trimesh.Trimesh(shape.V.copy(), shape.F.copy(), process=False, metadata={"name": shape.name})


def from_pyfm(mesh, name: str | None = None) -> Shape:
    """A ``Shape`` of a pyFM ``TriMesh`` (its vertices and faces, in order; its name unless ``name``).

    Examples
    --------
    >>> from gisif.synthetic import star
    >>> from_pyfm(to_pyfm(star(1).shape))
    <gisif.Shape(name='star', V.shape=(182, 3), F.shape=(360, 3))>
    """
    pyfm = _module("pyFM.mesh", "pyfmaps", "from_pyfm")
    if not isinstance(mesh, pyfm.TriMesh):
        raise ParameterError(f"{named('mesh')} = {type(mesh).__name__} must be a "
                             f"pyFM.mesh.TriMesh")
    return as_shape(mesh.vertices, mesh.faces, name or mesh.name or "shape")


def to_pyfm(shape):
    """A pyFM ``TriMesh`` of a mesh; of an ``Analysis``, one that holds its operator and spectrum.

    With an ``Analysis`` the TriMesh's ``stiffness`` and ``mass`` are gisif's (``stiffness_and_mass`` with the
    analysis's mass and operator) and its ``eigenvalues`` / ``eigenvectors`` every pair gisif solved (those of
    ``analyze(..., solve_k=)`` too), so that ``mesh.process(k)`` for ``k`` up to that many needs no new solve.
    pyFM's ``FunctionalMapping.preprocess`` asks for ``max(k_process, k_descr)`` pairs (200 and 128 by default) and
    solves again where the mesh holds fewer: pass ``k_process`` and ``k_descr`` at most ``mesh.eigenvalues.size``
    (or analyze with ``solve_k=200``).

    Examples
    --------
    >>> import gisif
    >>> from gisif.synthetic import star
    >>> mesh = to_pyfm(gisif.analyze(star(1).shape, k=30)).process(k=20)  # no new solve: gisif's first 20
    >>> mesh.eigenvectors.shape, mesh.mass.shape
    ((182, 20), (182, 182))
    >>> from pyFM.functional import FunctionalMapping
    >>> a = to_pyfm(gisif.analyze(star(1).shape, k=30, solve_k=60))
    >>> k = a.eigenvalues.size
    >>> FunctionalMapping(a, a).preprocess(k_process=k, k_descr=k, n_descr=10).mesh1.eigenvalues.size
    60
    """
    pyfm = _module("pyFM.mesh", "pyfmaps", "to_pyfm")
    analysis = shape if isinstance(shape, Analysis) else None
    shape = _shape_of(shape, "shape")
    if shape.is_point_cloud:
        raise ParameterError(f"{shape.name}: a pyFM TriMesh needs faces; this {named('shape')} is a point cloud")
    mesh = pyfm.TriMesh(shape.V.copy(), shape.F.copy(), name=shape.name)
    if analysis is not None:
        params = analysis.params
        mesh.stiffness, mesh.mass = stiffness_and_mass(shape, mass=params.mass, operator=params.operator)
        solved = analysis.extended or analysis.spectrum
        mesh.eigenvalues = solved.eigenvalues.copy()
        mesh.eigenvectors = solved.eigenvectors.copy()
    return mesh
