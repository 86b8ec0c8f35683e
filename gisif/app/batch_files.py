"""What a batch reads and writes: its parameters, the inputs' output names, result paths, manifests, the summary.

An input found in a folder is named by its path inside that folder, so no two inputs collide; names stay
inside the output folder and apart from the batch's own files. Each shape's results come with a manifest of
its input's hash, the parameters and the outputs' checksums; a result counts (is skipped on a rerun) only while
its manifest still matches (``stale_reason``).
"""

from __future__ import annotations

import glob
import hashlib
import json
import os
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

from ..analysis.params import Params
from ..errors import ParameterError, ShapeFileError
from ..files import file_sha256, read_json, staged, to_json, write_text
from ..shapes.io import MESH_SUFFIXES, POINT_SUFFIXES
from ..version import __version__


@dataclass(frozen=True)
class BatchParams:
    """What every shape of a batch shares: the analysis parameters, whether to score, BLAS threads per worker,
    and the spectrum cache folder (None: no cache).

    Examples
    --------
    >>> BatchParams(Params(k=30)).digest() == BatchParams(Params(k=30), threads=2, cache="/tmp/c").digest()
    True
    """

    analysis: Params = Params()
    evaluate: bool = False
    threads: int = 1
    cache: str | None = None

    def digest(self) -> str:
        """Hash of the parameters that change results (not ``threads`` or ``cache``)."""
        settings = {**self.analysis.to_json(), "evaluate": self.evaluate, "version": __version__}
        return hashlib.sha256(json.dumps(settings, sort_keys=True).encode()).hexdigest()[:16]


def expand_inputs(inputs: Iterable[str], out_dir: str | os.PathLike | None = None) -> dict[Path, str]:
    """Files, folders (searched recursively for shape files) and glob patterns, each with its output name.

    A file in a folder is named by its path inside that folder without the suffix
    (``a/cat``), a file or pattern match by its stem. Hidden files and folders (a name part
    starting with ``.``) and everything inside ``out_dir`` (the batch's own results) are not
    searched; a file named explicitly must have a name that is not hidden. Two inputs whose
    outputs would share a file, or an input whose outputs would be the batch's own files
    (``summary.csv``/``summary.json``, another shape's ``NAME.manifest.json``), are refused, naming both.

    Returns
    -------
    dict
        ``{path: name}``, sorted by path.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> (d / "a").mkdir(); _ = (d / "a" / "cat.off").write_text(""); _ = (d / "cat.ply").write_text("")
    >>> _ = (d / "b.txt.bak").write_text("")
    >>> sorted(expand_inputs([str(d)]).values())
    ['a/cat', 'cat']
    """
    results = None if out_dir is None else Path(out_dir).resolve()
    found: dict[Path, str] = {}
    for item in inputs:
        path = Path(item)
        if path.is_dir():
            named = {p: p.relative_to(path).with_suffix("").as_posix() for p in _shape_files(path)
                     if not _hidden(p.relative_to(path)) and not _inside(p, results)}
        elif path.is_file():
            named = {path: path.stem}
        else:
            matches = [Path(p) for p in glob.glob(item, recursive=True)]
            if not matches:
                raise ParameterError(f"{item}: no such file, folder or matching pattern")
            named = {p: p.stem for p in matches if p.is_file() and not _inside(p, results)}
        for p, name in named.items():
            found.setdefault(p, name)
    return _refuse_collisions(dict(sorted(found.items())))


def _shape_files(folder: Path) -> list[Path]:
    """The files in ``folder`` (recursively) whose suffix is a shape format's."""
    suffixes = MESH_SUFFIXES + POINT_SUFFIXES
    return [p for p in folder.rglob("*") if p.is_file() and p.suffix.lower() in suffixes]


def left_out(inputs: Iterable[str], out_dir: str | os.PathLike) -> dict[str, int]:
    """How many shape files in the input folders ``expand_inputs`` leaves out, and why: ``"hidden"`` (a name part
    starting with ``.``) and ``"inside the output folder"`` (the batch's own results).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> _ = (d / ".cat.off").write_text(""); _ = (d / "cat.off").write_text("")
    >>> left_out([str(d)], d / "out")
    {'hidden': 1, 'inside the output folder': 0}
    """
    results = Path(out_dir).resolve()
    counts = {"hidden": 0, "inside the output folder": 0}
    for folder in (Path(item) for item in inputs if Path(item).is_dir()):
        for p in _shape_files(folder):
            if _inside(p, results):
                counts["inside the output folder"] += 1
            elif _hidden(p.relative_to(folder)):
                counts["hidden"] += 1
    return counts


def _hidden(relative: Path) -> bool:
    return any(part.startswith(".") for part in relative.parts)


def _inside(path: Path, folder: Path | None) -> bool:
    return folder is not None and path.resolve().is_relative_to(folder)


#: The batch's own files in its output folder.
SUMMARY_FILES = ("summary.csv", "summary.json")


def _refuse_collisions(named: dict[Path, str]) -> dict[Path, str]:
    owners: dict[str, Path | None] = dict.fromkeys(SUMMARY_FILES)
    for path, name in named.items():
        if not name or _hidden(Path(name)) or any(part in ("", ".", "..") for part in name.split("/")):
            raise ParameterError(f"{path}: its output name {name!r} would be hidden or outside the output folder; "
                                 "rename the file")
        for output in result_paths(Path(), name).values():
            key = output.as_posix()
            if key in owners:
                other = owners[key]
                theirs = "the batch's own summary" if other is None else str(other)
                raise ParameterError(f"{theirs} and {path} would both write {key}; rename one, or give their folder "
                                     "so that names keep the path inside it")
            owners[key] = path
    return named


def ground_truth(path: Path) -> dict | None:
    """Symmetry ground truth found beside a shape: ``NAME.vts`` + ``NAME.sym.vts`` or ``FILE.symmetry.npz``."""
    sidecar = path.with_name(path.name + ".symmetry.npz")
    if sidecar.is_file():
        return {"symmetry": sidecar}
    a, b = path.with_suffix(".vts"), path.with_suffix(".sym.vts")
    if a.is_file() and b.is_file():
        return {"pairs": (a, b)}
    return None


def result_paths(out_dir: Path, name: str) -> dict[str, Path]:
    """The outputs of the input named ``name`` (``a/cat``): ``out_dir/a/cat.{npz,ply,json}`` and its manifest."""
    base = Path(out_dir) / name
    return {ext: base.with_name(f"{base.name}.{ext}") for ext in ("npz", "ply", "json", "manifest.json")}


def manifest(path: Path, paths: dict[str, Path], params: BatchParams, row: dict) -> dict:
    """What a result was made from and what it holds: input hash, parameters hash, output checksums, the row."""
    return {"input": str(path), "input_sha256": file_sha256(path), "parameters_hash": params.digest(),
            "outputs": {ext: file_sha256(paths[ext]) for ext in RESULT_FILES}, "row": row}


#: The result files of a shape, whose checksums its manifest records.
RESULT_FILES = ("npz", "ply", "json")
#: ``stale_reason`` for results that a batch did not write (no manifest): never replaced without ``force``.
FOREIGN = "results exist that no batch manifest describes"


def stale_reason(path: Path, paths: dict[str, Path], params: BatchParams) -> tuple[str, dict | None]:
    """Why the results of ``path`` cannot be reused (``""`` when they can), and the manifest read.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> stale_reason(d / "x.off", result_paths(d, "x"), BatchParams())[0]
    'no results yet'
    """
    if not paths["manifest.json"].exists():
        return ("no results yet" if not any(paths[ext].exists() for ext in RESULT_FILES) else FOREIGN), None
    try:
        record = read_json(paths["manifest.json"])
    except ShapeFileError:
        return "its manifest is damaged", None
    if not _valid_manifest(record):
        return "its manifest is damaged", None
    if record["parameters_hash"] != params.digest():
        return "other parameters", None
    try:
        if record["input_sha256"] != file_sha256(path):
            return "the input changed", None
        changed = [ext for ext in RESULT_FILES if file_sha256(paths[ext]) != record["outputs"][ext]]
    except OSError:
        return "its results are incomplete", None
    if changed:
        return f"its {', '.join(changed)} changed or are damaged", None
    if record["row"].get("vertices") != (described := described_row(paths))["vertices"] or record["row"].get(
            "groups") != described["groups"]:
        return "its manifest's row does not describe its results", None
    return "", {**record, "row": {**record["row"], **described}}


def described_row(paths: dict[str, Path]) -> dict:
    """The size and the group count of a shape's results, read from its result JSON (which its manifest's
    checksum ties to the manifest): a reused row reports these, never the manifest's own copy."""
    summary = read_json(paths["json"])
    return {"vertices": summary.get("shape", {}).get("vertices"), "groups": len(summary.get("groups", []))}


def _valid_manifest(record: dict) -> bool:
    """Whether a manifest has the fields ``manifest`` writes, of their types."""
    outputs = record.get("outputs")
    return (all(isinstance(record.get(key), str) for key in ("parameters_hash", "input_sha256"))
            and isinstance(record.get("row"), dict) and isinstance(outputs, dict)
            and sorted(outputs) == sorted(RESULT_FILES) and all(isinstance(v, str) for v in outputs.values()))


SUMMARY_COLUMNS = ("name", "shape", "status", "vertices", "groups", "seconds", "invariance_max", "error")


def write_summary(rows: list[dict], out_dir: Path) -> None:
    """``summary.csv`` (one row per shape) and ``summary.json`` (the full rows), written together."""
    import csv
    import io

    text = io.StringIO()
    writer = csv.DictWriter(text, fieldnames=SUMMARY_COLUMNS, extrasaction="ignore")
    writer.writeheader()
    for row in rows:
        writer.writerow({**row, **{"invariance_max": row.get("scores", {}).get("invariance_max")}})
    with staged([out_dir / name for name in SUMMARY_FILES]) as (csv_path, json_path):
        write_text(csv_path, text.getvalue())
        write_text(json_path, to_json({"shapes": rows}))
