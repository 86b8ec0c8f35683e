"""Saved results: ``STEM.npz``, ``STEM.ply`` and ``STEM.json`` of an analysis, written together and read back."""

from __future__ import annotations

import json
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

from ..errors import ParameterError, ShapeFileError
from ..shapes.io import atomic_paths, claim_outputs, to_json, write_npz, write_ply, write_vtu
from ..shapes.shape import Shape
from ..spectral.spectrum import Spectrum
from ..version import versions
from .params import Params
from .result import Analysis


#: Mesh formats ``write_analysis`` writes the fields in: PLY (MeshLab) and VTU (ParaView).
MESH_FORMATS = ("ply", "vtu")

#: The mesh files are for viewing: their field columns are single precision (7 digits; half the bytes and 40% of
#: the write time at 80k vertices). The npz keeps double precision unless ``float32``.
MESH_FLOAT32 = True


def output_paths(out_dir: Path, stem: str, formats: tuple[str, ...] = ("ply",)) -> dict[str, Path]:
    """Where ``write_analysis`` puts each file.

    Examples
    --------
    >>> sorted(output_paths(Path("out"), "star", ("ply", "vtu")))
    ['json', 'npz', 'ply', 'vtu']
    """
    unknown = sorted(set(formats) - set(MESH_FORMATS))
    if unknown:
        raise ParameterError(f"formats {unknown} are not among {', '.join(MESH_FORMATS)}", arguments=("formats",))
    return {ext: Path(out_dir) / f"{stem}.{ext}" for ext in ("npz", *formats, "json")}


def write_analysis(analysis: Analysis, out_dir: Path, force: bool = False, extra: dict | None = None,
                   formats: tuple[str, ...] = ("ply",), float32: bool = False,
                   compressed: bool = False) -> dict[str, Path]:
    """Write ``STEM.npz``, ``STEM.ply`` (or ``STEM.vtu``, as ``formats`` says) and ``STEM.json`` into ``out_dir``.

    The files are written to temporary names and renamed together when all
    are complete, so an interrupted run leaves none of them. If any of them exists
    and ``force`` is false, or another run claims them (``gisif.shapes.io.claim_outputs``;
    take the claim before the computation to fail early), nothing is written.

    The npz holds the shape too (``vertices``, ``faces`` for a mesh), so that ``read_analysis`` needs
    nothing else. When the shape has ``source_ids`` (a component or a repaired mesh), the npz
    also holds ``source_vertex_ids``. ``extra`` is merged into the JSON summary.
    The PLY shows the first non-constant GISIF as ``quality`` and vertex colours
    (``gisif.shapes.io.write_ply``); its fields, and the VTU's, are single precision
    (``MESH_FLOAT32``). ``float32`` stores the npz's fields in single precision too,
    ``compressed`` deflates the npz. The files are written side by side (threads).

    Returns
    -------
    dict
        ``{"npz": path, "ply": path, "json": path}`` (``"vtu"`` with that format)
    """
    paths = output_paths(out_dir, analysis.shape.name, tuple(formats))
    fields = {"gisif": analysis.gisifs, "sfe": analysis.sfe}
    with claim_outputs(paths.values(), force), atomic_paths(list(paths.values())) as files:
        written = dict(zip(paths, files))
        jobs = [lambda: write_npz(written["npz"], _arrays(analysis, float32), atomic=False, compressed=compressed),
                lambda: written["json"].write_text(to_json({**summary(analysis), **(extra or {})}))]
        if "ply" in written:
            jobs.append(lambda: write_ply(written["ply"], analysis.shape, fields, atomic=False,
                                          quality=shown_field(analysis), float32=MESH_FLOAT32))
        if "vtu" in written:
            jobs.append(lambda: write_vtu(written["vtu"], analysis.shape, fields, atomic=False, float32=MESH_FLOAT32))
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


def read_analysis(npz_path: Path, shape: Shape | None = None, *, check: bool = True) -> Analysis:
    """An analysis saved by ``write_analysis``: ``STEM.npz`` and the ``STEM.json`` beside it.

    Parameters
    ----------
    npz_path : path
        The ``STEM.npz`` file.
    shape : Shape, optional
        The shape it was computed for, to use instead of the one saved in the file (needed for
        files without ``vertices``, written before gisif 0.2).
    check : bool
        With ``shape``: refuse it (``ShapeFileError``) unless its vertex count, faces and positions
        (to 1e-9 of its size, or of the shape analyzed after scaling, see ``analyze``) are the saved ones.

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
        raise ParameterError("read_analysis takes the npz path first: read_analysis(npz_path, shape=None)",
                             arguments=("npz_path",))
    npz_path = Path(npz_path)
    try:
        data = np.load(npz_path, allow_pickle=False)
        summary_data = json.loads(npz_path.with_suffix(".json").read_text())
        saved = _saved_shape(data, summary_data, npz_path)
        result = _analysis(data, summary_data, shape or saved)
    except ShapeFileError:
        raise
    except Exception as exc:  # a damaged file fails in zipfile, zlib or numpy in many ways; all mean "not a result"
        raise ShapeFileError(f"{npz_path}: not a gisif result with its .json beside it ({exc})") from exc
    if shape is None and saved is None:
        raise ShapeFileError(f"{npz_path} holds no vertices (written before gisif 0.2); pass the shape it was "
                             "computed for: read_analysis(npz_path, shape)", arguments=("shape",))
    if shape is not None and check:
        _check_shape(shape, saved, result.spectrum, npz_path)
    return result


def _saved_shape(data, summary_data: dict, npz_path: Path) -> Shape | None:
    """The shape stored in the npz (None in files without ``vertices``)."""
    if "vertices" not in data:
        return None
    name = summary_data.get("shape", {}).get("name", npz_path.stem)
    ids = data["source_vertex_ids"] if "source_vertex_ids" in data else None
    return Shape(data["vertices"], data["faces"] if "faces" in data else None, name, source_ids=ids)


def _analysis(data, summary_data: dict, shape: Shape) -> Analysis:
    """The ``Analysis`` of the npz arrays and the JSON summary, for ``shape``."""
    record = summary_data["parameters"]
    double = {key: np.asarray(data[key], dtype=np.float64) for key in ("eigenvectors", "gisifs", "sfe")}
    spectrum = Spectrum(data["eigenvalues"], double["eigenvectors"], data["mass"], record.get("solver", {}))
    table_keys = {"group", "start", "stop", "eigenvalue", "multiplicity", "in_sfe"}
    evidence = [{key: value for key, value in row.items() if key not in table_keys}
                for row in summary_data.get("groups", [])]
    return Analysis(shape, spectrum, data["groups"], double["gisifs"], data["sfe_columns"], double["sfe"],
                    Params.from_json(record), float(record["next_eigenvalue"]), summary_data.get("timings", {}),
                    evidence if any(evidence) else [], tuple(record.get("warnings", ())),
                    record.get("gisif_version", "unknown"))


def _check_shape(shape: Shape, saved: Shape | None, spectrum: Spectrum, npz_path: Path) -> None:
    """Refuse a ``shape`` that is not the one the result in ``npz_path`` was computed for."""
    n = spectrum.eigenvectors.shape[0]
    if shape.n_vertices != n:
        raise ShapeFileError(f"{npz_path} holds {n} vertices, the shape has {shape.n_vertices}; pass the shape it "
                             "was computed for (or none: the file has its own)", arguments=("shape",))
    if saved is None:
        return
    same_faces = (shape.F is None) == (saved.F is None) and (shape.F is None or np.array_equal(shape.F, saved.F))
    scale = float(spectrum.info.get("scale", 1.0))  # ``analyze`` divides very large or small shapes by ``scale``
    same_places = any(np.allclose(shape.V, saved.V * factor, rtol=0, atol=1e-9 * saved.diameter * factor)
                      for factor in (1.0, scale))
    if not (same_faces and same_places):
        what = "faces" if not same_faces else "vertex positions"
        raise ShapeFileError(f"{npz_path} was computed for other {what} than the shape's; pass the shape it was "
                             "computed for, none (the file has its own) or check=False", arguments=("shape", "check"))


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
