"""Saved results: ``STEM.npz``, ``STEM.ply`` and ``STEM.json`` of an analysis, written together and read back."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..errors import ShapeFileError
from ..shapes.io import atomic_paths, claim_outputs, to_json, write_npz, write_ply
from ..shapes.shape import Shape
from ..spectral.spectrum import Spectrum
from .params import Params
from .result import Analysis


def output_paths(out_dir: Path, stem: str) -> dict[str, Path]:
    """Where ``write_analysis`` puts each file."""
    return {ext: Path(out_dir) / f"{stem}.{ext}" for ext in ("npz", "ply", "json")}


def write_analysis(analysis: Analysis, out_dir: Path, force: bool = False,
                   extra: dict | None = None) -> dict[str, Path]:
    """Write ``STEM.npz``, ``STEM.ply`` and ``STEM.json`` into ``out_dir``.

    The three files are written to temporary names and renamed together when all
    are complete, so an interrupted run leaves none of them. If any of them exists
    and ``force`` is false, or another run claims them (``gisif.shapes.io.claim_outputs``;
    take the claim before the computation to fail early), nothing is written.

    When the shape has ``source_ids`` (a component or a repaired mesh), the npz
    also holds ``source_vertex_ids``. ``extra`` is merged into the JSON summary.

    Returns
    -------
    dict
        ``{"npz": path, "ply": path, "json": path}``
    """
    paths = output_paths(out_dir, analysis.shape.name)
    spec = analysis.spectrum
    ids = {} if analysis.shape.source_ids is None else {"source_vertex_ids": analysis.shape.source_ids}
    with claim_outputs(paths.values(), force), atomic_paths(list(paths.values())) as (npz, ply, summary_json):
        write_npz(npz, {
            **ids,
            "eigenvalues": spec.eigenvalues,
            "eigenvectors": spec.eigenvectors,
            "mass": spec.mass,
            "groups": analysis.groups,
            "group_values": analysis.group_values,
            "gisifs": analysis.gisifs,
            "sfe_columns": analysis.sfe_columns,
            "sfe": analysis.sfe,
        }, atomic=False)
        write_ply(ply, analysis.shape, {"gisif": analysis.gisifs, "sfe": analysis.sfe}, atomic=False)
        summary_json.write_text(to_json({**summary(analysis), **(extra or {})}))
    return paths


def read_analysis(shape: Shape, npz_path: Path) -> Analysis:
    """An analysis saved by ``write_analysis`` (``STEM.npz`` and ``STEM.json`` beside it), for ``shape``."""
    npz_path = Path(npz_path)
    try:
        data = np.load(npz_path, allow_pickle=False)
        summary_data = json.loads(npz_path.with_suffix(".json").read_text())
        record = summary_data["parameters"]
        spectrum = Spectrum(data["eigenvalues"], data["eigenvectors"], data["mass"], record.get("solver", {}))
        table_keys = {"group", "start", "stop", "eigenvalue", "multiplicity", "in_sfe"}
        evidence = [{key: value for key, value in row.items() if key not in table_keys}
                    for row in summary_data.get("groups", [])]
        result = Analysis(shape, spectrum, data["groups"], data["gisifs"], data["sfe_columns"], data["sfe"],
                          Params.from_json(record), float(record["next_eigenvalue"]),
                          summary_data.get("timings", {}), evidence if any(evidence) else [],
                          tuple(record.get("warnings", ())), record.get("gisif_version", "unknown"))
    except Exception as exc:  # a damaged file fails in zipfile, zlib or numpy in many ways; all mean "not a result"
        raise ShapeFileError(f"{npz_path}: not a gisif result with its .json beside it ({exc})") from exc
    if spectrum.eigenvectors.shape[0] != shape.n_vertices:
        raise ShapeFileError(f"{npz_path} holds {spectrum.eigenvectors.shape[0]} vertices, the shape has "
                             f"{shape.n_vertices}; pass the shape it was computed for")
    return result


def summary(analysis: Analysis) -> dict:
    """The JSON summary: shape size, parameters, timings and the group table."""
    shape = analysis.shape
    return {
        "shape": {"name": shape.name, "vertices": shape.n_vertices,
                  "faces": 0 if shape.F is None else len(shape.F), "area": analysis.spectrum.area},
        "parameters": analysis.record(),
        "timings": analysis.timings,
        "groups": analysis.group_table(),
    }
