"""Saved results: ``STEM.npz``, ``STEM.ply`` and ``STEM.json`` of an analysis, written together and read back."""

from __future__ import annotations

import secrets
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

from .. import checks
from ..checks import flag, instance
from ..errors import ArgumentTypeError, ShapeFileError, named
from ..files import claim, read_json, staged, to_json, write_text
from ..npz import npz_headers, read_npz, write_npz
from .field_files import write_fields_ply, write_fields_vtu
from ..shapes.shape import Shape
from ..spectral.spectrum import Spectrum
from ..version import versions
from .layout import output_paths
from .params import Params
from .result import Analysis


#: The mesh files are for viewing: their field columns are single precision (7 digits; half the bytes, and less
#: time: docs/experiments/implementation_choices.md). The npz keeps double precision unless ``float32``.
MESH_FLOAT32 = True


def write_analysis(analysis: Analysis, out_dir: Path, force: bool = False, extra: dict | None = None,
                   formats: tuple[str, ...] = ("ply",), float32: bool = False,
                   compressed: bool = False) -> dict[str, Path]:
    """Write ``STEM.npz``, ``STEM.ply`` (or ``STEM.vtu``, as ``formats`` says) and ``STEM.json`` into ``out_dir``.

    The files are staged and renamed when all are complete, the JSON last
    (``gisif.files.staged``): an interrupted run leaves the old set, or a set without
    its JSON, which ``read_analysis`` refuses. The npz and the JSON carry the same
    random ``output_token``, so a JSON beside another run's npz is refused too. If any of
    them exists and ``force`` is false, or another run claims them (``gisif.files.claim``;
    take the claim before the computation to fail early), nothing is written.

    The npz holds the shape too (``vertices``, ``faces`` for a mesh), so that ``read_analysis`` needs
    nothing else. When the shape has ``source_ids`` (a component or a repaired mesh), the npz
    also holds ``source_vertex_ids``. ``extra`` is merged into the JSON summary.
    The PLY shows the first non-constant GISIF as ``quality`` and vertex colours
    (``gisif.analysis.field_files.write_fields_ply``); its fields, and the VTU's, are single precision
    (``MESH_FLOAT32``). ``float32`` stores the npz's fields in single precision too,
    ``compressed`` deflates the npz. The files are written side by side (threads).

    Returns
    -------
    dict
        ``{"npz": path, "ply": path, "json": path}`` (``"vtu"`` with that format)
    """
    instance(analysis, Analysis, "analysis", "a gisif Analysis (gisif.analyze)")
    force, float32, compressed = flag(force, "force"), flag(float32, "float32"), flag(compressed, "compressed")
    if isinstance(formats, str):
        formats = (formats,)
    paths = output_paths(checks.path(out_dir, "out_dir"), analysis.shape.name, tuple(formats))
    fields = {"gisif": analysis.gisifs, "sfe": analysis.sfe}
    token = secrets.token_hex(8)
    with claim(paths.values(), force), staged(paths.values()) as files:
        written = dict(zip(paths, files))
        arrays = {**_arrays(analysis, float32), "output_token": np.str_(token)}
        jobs = [lambda: write_npz(written["npz"], arrays, atomic=False, compressed=compressed),
                lambda: write_text(written["json"], to_json({**summary(analysis), **(extra or {}),
                                                              "output_token": token}))]
        if "ply" in written:
            jobs.append(lambda: write_fields_ply(written["ply"], analysis.shape, fields, quality=shown_field(analysis),
                                                 float32=MESH_FLOAT32, atomic=False))
        if "vtu" in written:
            jobs.append(lambda: write_fields_vtu(written["vtu"], analysis.shape, fields, atomic=False,
                                                 float32=MESH_FLOAT32))
        with ThreadPoolExecutor(max_workers=len(jobs)) as pool:  # file writes release the GIL
            for job in [pool.submit(job) for job in jobs]:
                job.result()
    return paths


def shown_field(analysis: Analysis) -> np.ndarray:
    """The field a mesh viewer should show first: the first non-constant GISIF (group 1), else group 0."""
    return analysis.gisifs[:, min(1, analysis.gisifs.shape[1] - 1)]


def _arrays(analysis: Analysis, float32: bool) -> dict[str, np.ndarray]:
    """The npz's arrays; with ``float32`` the vertex fields in single precision (eigenvalues stay double)."""
    spec = analysis.spectrum
    shape = analysis.shape
    ids = {} if shape.source_ids is None else {"source_vertex_ids": shape.source_ids}
    faces = {} if shape.F is None else {"faces": shape.F}
    single = (lambda a: a.astype(np.float32)) if float32 else (lambda a: a)
    return {
        "vertices": shape.V,
        **faces,
        **ids,
        "eigenvalues": spec.eigenvalues,
        "eigenvectors": single(spec.eigenvectors),
        "mass": spec.mass,
        "groups": analysis.groups,
        "group_values": analysis.group_values,
        "gisifs": single(analysis.gisifs),
        "sfe_columns": analysis.sfe_columns,
        "sfe": single(analysis.sfe),
    }


#: The arrays of ``STEM.npz`` and their shapes (``n`` vertices, ``k`` eigenpairs, ``g`` groups, ``m`` SFE columns).
SAVED_ARRAYS = {"eigenvalues": ("k",), "eigenvectors": ("n", "k"), "mass": ("n",), "groups": ("g", 2),
                "group_values": ("g",), "gisifs": ("n", "g"), "sfe_columns": ("m",), "sfe": ("n", "m")}
#: Largest relative disagreement accepted between saved arrays that determine each other (GISIFs and
#: eigenvectors, SFE and GISIFs, ΦᵀSΦ and I): far above the rounding of single-precision storage (~1e-6).
SAVED_TOLERANCE = 1e-3
#: ``read_analysis``'s bar on backward errors and on ΦᵀSΦ − I, by the eigenvectors' storage: 100× the solver's bar
#: (1e-8) for float64 files, ~1000× float32's rounding for float32 ones; an edited eigenvalue, eigenvector or vertex
#: gives errors of order 1e-3 and above.
READ_TOLERANCE = {"float64": 1e-6, "float32": 1e-4}


def read_analysis(npz_path: Path, shape: Shape | None = None, *, check: bool = True) -> Analysis:
    """An analysis saved by ``write_analysis``: ``STEM.npz`` and the ``STEM.json`` beside it.

    Every array is checked before it is used: the headers against the shape and the JSON
    (nothing larger is read), then the values (finite, sorted eigenvalues, positive mass,
    groups that tile the spectrum, SFE columns among the groups, GISIFs and SFE that follow
    from the eigenvectors, S-orthonormal eigenvectors) and the npz's and JSON's shared
    ``output_token``.

    Parameters
    ----------
    npz_path : path
        The ``STEM.npz`` file; it holds the shape (``vertices``, ``faces``).
    shape : Shape, optional
        The shape it was computed for, to use instead of the saved one (needed for files without
        ``vertices``, written before gisif 0.2). Its vertex count must be the file's.
    check : bool
        With ``shape``: refuse it unless its faces and positions (to 1e-9 of its size, or of the shape
        analyzed after scaling, see ``analyze``) are the saved ones.

    Raises
    ------
    ShapeFileError
        If the JSON is missing (an interrupted write), any check fails, or ``shape`` is not the one
        the file was computed for; the message says which.

    Examples
    --------
    >>> import tempfile, gisif
    >>> from gisif.synthetic import star
    >>> folder = tempfile.mkdtemp()
    >>> paths = gisif.write_analysis(gisif.analyze(star(1).shape, k=30), folder)
    >>> read_analysis(paths["npz"]).shape
    <gisif.Shape(name='star', V.shape=(182, 3), F.shape=(360, 3))>
    """
    if isinstance(npz_path, Shape):
        raise ArgumentTypeError("read_analysis takes the npz path first: read_analysis(npz_path, shape=None)",
                                arguments=("npz_path",))
    npz_path = checks.path(npz_path, "npz_path")
    if shape is not None:
        instance(shape, Shape, "shape", "a gisif Shape (or None: the file holds its own)")
    check = flag(check, "check")
    json_path = npz_path.with_suffix(".json")
    if not json_path.is_file():
        raise ShapeFileError(f"{npz_path}: {json_path.name} is missing beside it (an interrupted or partial result); "
                             "analyze the shape again")
    try:
        summary_data = read_json(json_path)
        headers = npz_headers(npz_path)
    except ShapeFileError as exc:
        raise _not_a_result(npz_path, exc) from exc
    vertices = headers.get("eigenvectors", ((None,), None))[0][0]
    if shape is None and "vertices" not in headers:
        raise ShapeFileError(f"{npz_path} holds no vertices (written before gisif 0.2); pass the "
                             f"{named('shape')} it was "
                             "computed for: read_analysis(npz_path, shape)")
    if shape is not None and vertices != shape.n_vertices:
        raise ShapeFileError(f"{npz_path} holds {vertices} vertices, the {named('shape')} has "
                             f"{shape.n_vertices}; pass the "
                             "shape it was computed for (or none: the file has its own)")
    try:
        record = summary_data["parameters"]
        sizes = {"n": vertices, "k": int(record["k"])}
        expected = {name: tuple(sizes.get(d, d) for d in dims) for name, dims in SAVED_ARRAYS.items()}
        optional = {"output_token": (), "source_vertex_ids": (vertices,), "vertices": (vertices, 3),
                    "faces": (None, 3)}
        data = read_npz(npz_path, expected, optional=optional)
        problem = saved_problem(data, summary_data)
        if problem:
            raise ValueError(problem)
        saved = _saved_shape(data, summary_data, npz_path)
        result = _analysis(data, summary_data, shape or saved)
    except Exception as exc:  # a damaged JSON record or array fails in many ways; all mean "not a result"
        raise _not_a_result(npz_path, exc) from exc
    if check and saved is not None:
        if shape is not None:
            _check_shape(shape, saved, result.spectrum, npz_path)
        problem = certificate_problem(saved, result, data["eigenvectors"].dtype)
        if problem:
            raise ShapeFileError(f"{npz_path}: not a gisif result of the mesh it holds ({problem}); analyze the shape "
                                 "again, or pass check=False to read it unchecked", arguments=("check",))
    return result


def certificate_problem(saved: Shape, analysis: Analysis, stored: np.dtype) -> str:
    """Why ``analysis`` is not a certified spectrum of the ``saved`` shape's operator, or ``""``: the operator is built
    again from the saved vertices and faces (with the recorded ``operator`` and ``mass``) and the eigenpairs checked
    as the spectrum cache checks an entry (``gisif.spectral.cache``): the same mass, every pair's backward error, S-
    orthonormal eigenvectors and the inertia count (no eigenvalue missing or invented), to the precision the
    eigenvectors were ``stored`` in. The next eigenvalue must lie at or above the last one.

    Examples
    --------
    >>> import dataclasses, gisif
    >>> from gisif.synthetic import sphere
    >>> a = gisif.analyze(sphere(1).shape, k=12)
    >>> certificate_problem(a.shape, a, np.dtype(np.float64))
    ''
    >>> scaled = dataclasses.replace(a.spectrum, eigenvalues=10 * a.spectrum.eigenvalues)
    >>> edited = dataclasses.replace(a, spectrum=scaled)
    >>> certificate_problem(a.shape, edited, np.dtype(np.float64))  # doctest: +ELLIPSIS
    'residual of pair ... > 1e-06'
    """
    from ..spectral.cache import certificate_mismatch
    from ..spectral.operators import laplace_beltrami

    spectrum = analysis.spectrum
    tolerance = READ_TOLERANCE.get(np.dtype(stored).name)
    if tolerance is None:
        return f"eigenvectors stored as {np.dtype(stored).name}, not float64 or float32"
    L, s = laplace_beltrami(saved, mass=analysis.params.mass, operator=analysis.params.operator)
    problem = certificate_mismatch(spectrum, L, s, tolerance=tolerance)
    last = spectrum.eigenvalues[-1]
    if not problem and not (analysis.next_eigenvalue >= last - SAVED_TOLERANCE * abs(last)):
        problem = f"next_eigenvalue {analysis.next_eigenvalue} is not a number at or above the last eigenvalue"
    return problem


def _saved_shape(data: dict, summary_data: dict, npz_path: Path) -> Shape | None:
    """The shape stored in the npz (None in files without ``vertices``)."""
    if "vertices" not in data:
        return None
    name = summary_data.get("shape", {}).get("name", npz_path.stem)
    return Shape(data["vertices"], data.get("faces"), name, source_ids=data.get("source_vertex_ids"))


def _analysis(data: dict, summary_data: dict, shape: Shape) -> Analysis:
    """The ``Analysis`` of the checked npz arrays and the JSON summary, for ``shape``."""
    record = summary_data["parameters"]
    double = {key: np.asarray(data[key], dtype=np.float64) for key in ("eigenvectors", "gisifs", "sfe")}
    spectrum = Spectrum(data["eigenvalues"], double["eigenvectors"], data["mass"], record.get("solver", {}))
    table_keys = {"group", "start", "stop", "eigenvalue", "multiplicity", "in_sfe"}
    evidence = [{key: value for key, value in row.items() if key not in table_keys}
                for row in summary_data.get("groups", [])]
    return Analysis(shape, spectrum, data["groups"].astype(np.int64), double["gisifs"],
                    data["sfe_columns"].astype(np.int64), double["sfe"], Params.from_json(record),
                    float(record["next_eigenvalue"]), summary_data.get("timings", {}),
                    evidence if any(evidence) else [], tuple(record.get("warnings", ())),
                    record.get("gisif_version", "unknown"))


def _check_shape(shape: Shape, saved: Shape, spectrum: Spectrum, npz_path: Path) -> None:
    """Refuse a ``shape`` whose faces or vertex positions are not those the result in ``npz_path`` was computed for."""
    same_faces = (shape.F is None) == (saved.F is None) and (shape.F is None or np.array_equal(shape.F, saved.F))
    scale = float(spectrum.info.get("scale", 1.0))  # ``analyze`` divides very large or small shapes by ``scale``
    same_places = any(np.allclose(shape.V, saved.V * factor, rtol=0, atol=1e-9 * saved.diameter * factor)
                      for factor in (1.0, scale))
    if not (same_faces and same_places):
        what = "faces" if not same_faces else "vertex positions"
        raise ShapeFileError(f"{npz_path} was computed for other {what} than the shape's; pass the "
                             f"{named('shape')} it was "
                             "computed for, none (the file has its own) or check=False", arguments=("shape", "check"))


def _not_a_result(npz_path: Path, exc: Exception) -> ShapeFileError:
    detail = str(exc).removeprefix(f"{npz_path}: ").removeprefix(f"{npz_path.with_suffix('.json')}: ")
    kind = "" if isinstance(exc, (ShapeFileError, ValueError)) else f"{type(exc).__name__}: "
    return ShapeFileError(f"{npz_path}: not a gisif result ({kind}{detail}); analyze the shape again")


def saved_problem(data: dict[str, np.ndarray], summary_data: dict) -> str:
    """Why saved arrays are not a consistent analysis (``""`` when they are).

    Examples
    --------
    >>> from gisif.synthetic import sphere
    >>> import gisif
    >>> a = gisif.analyze(sphere(1).shape, k=12)
    >>> arrays = {**_arrays(a, False), "groups": a.groups[::-1]}
    >>> saved_problem(arrays, {})
    'groups do not tile the spectrum from 0 in increasing ranges'
    """
    values, mass = data["eigenvalues"], data["mass"]
    groups, columns = data["groups"], data["sfe_columns"]
    if not all(np.isfinite(np.asarray(data[name], dtype=np.float64)).all() for name in SAVED_ARRAYS):
        return "non-finite values"
    if np.any(np.diff(values) < -SAVED_TOLERANCE * max(1.0, float(np.abs(values).max(initial=0)))):
        return "eigenvalues not in ascending order"
    if not np.all(mass > 0):
        return "zero or negative mass"
    integral = [name for name in ("groups", "sfe_columns", "faces", "source_vertex_ids")
                if name in data and not np.issubdtype(data[name].dtype, np.integer)]
    if integral:
        return f"{integral[0]} are not integers"
    if len(groups) and not (groups[0, 0] == 0 and np.all(groups[:, 0] < groups[:, 1])
                            and np.all(groups[1:, 0] == groups[:-1, 1]) and groups[-1, 1] <= len(values)):
        return "groups do not tile the spectrum from 0 in increasing ranges"
    inside = not len(columns) or 0 <= columns.min() <= columns.max() < len(groups)
    if len(np.unique(columns)) != len(columns) or not inside:
        return "sfe_columns are not distinct groups"
    means = np.array([values[a:b].mean() for a, b in groups])
    if np.abs(data["group_values"] - means).max(initial=0) > SAVED_TOLERANCE * max(1.0, float(np.abs(means).max(
            initial=0))):
        return "group_values are not the means of the groups' eigenvalues"
    table = [(row.get("start"), row.get("stop")) for row in summary_data.get("groups", [])]
    if table and table != [tuple(int(i) for i in row) for row in groups]:
        return "the JSON's group table is not the npz's groups"
    token = summary_data.get("output_token")
    if token is not None or "output_token" in data:
        if str(data.get("output_token", "")) != token:
            return "its JSON belongs to another run (output_token differs); analyze the shape again"
    return _derived_problem(data)


def _derived_problem(data: dict[str, np.ndarray]) -> str:
    """Whether the GISIFs, SFE and ΦᵀSΦ follow from the eigenvectors, to ``SAVED_TOLERANCE``."""
    from ..invariants.descriptors import gisifs
    from ..invariants.embedding import sfe

    vectors = np.asarray(data["eigenvectors"], dtype=np.float64)
    mass = np.asarray(data["mass"], dtype=np.float64)
    gram = vectors.T @ (mass[:, None] * vectors)
    if np.abs(gram - np.eye(len(gram))).max() > SAVED_TOLERANCE:
        return "eigenvectors are not S-orthonormal"
    fields = gisifs(vectors, data["groups"])
    saved = np.asarray(data["gisifs"], dtype=np.float64)
    if np.abs(saved - fields).max() > SAVED_TOLERANCE * max(np.abs(fields).max(initial=0), 1e-300):
        return "gisifs do not follow from the eigenvectors and groups"
    embedding = sfe(saved, mass, data["sfe_columns"])
    if np.abs(np.asarray(data["sfe"], dtype=np.float64) - embedding).max() > SAVED_TOLERANCE * max(
            np.abs(embedding).max(initial=0), 1e-300):
        return "sfe does not follow from the gisifs and sfe_columns"
    return ""


def summary(analysis: Analysis) -> dict:
    """The JSON summary: shape size, parameters, timings, the group table and the versions that produced it."""
    shape = analysis.shape
    return {
        "shape": {"name": shape.name, "vertices": shape.n_vertices,
                  "faces": 0 if shape.F is None else len(shape.F), "area": analysis.spectrum.area},
        "parameters": analysis.record(),
        "timings": analysis.timings,
        "groups": analysis.group_table(),
        "versions": versions(),
    }
