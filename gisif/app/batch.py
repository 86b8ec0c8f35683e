"""Many shapes at once: a local process pool by default, a Dask cluster when one is given.

Each shape gets the outputs of ``gisif analyze`` in one folder; a shape whose
results exist with the same parameters is skipped, so an interrupted batch
resumes where it stopped. A failure on one shape is recorded with its reason and
does not stop the others.
"""

from __future__ import annotations

import glob
import hashlib
import json
import os
import time
import traceback
import warnings
from collections.abc import Callable, Iterable
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from pathlib import Path

from ..analysis.params import Params
from ..errors import GisifError, GisifWarning, ParameterError
from ..shapes.io import MESH_SUFFIXES, POINT_SUFFIXES, atomic_paths, to_json
from ..version import __version__

THREAD_VARIABLES = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


@dataclass(frozen=True)
class BatchParams:
    """What every shape of a batch shares: the analysis parameters, whether to score, BLAS threads per worker.

    Examples
    --------
    >>> BatchParams(Params(k=30)).digest() == BatchParams(Params(k=30), threads=2).digest()
    True
    """

    analysis: Params = Params()
    evaluate: bool = False
    threads: int = 1

    def digest(self) -> str:
        """Hash of the parameters that change results (not ``threads``)."""
        settings = {**self.analysis.to_json(), "evaluate": self.evaluate, "version": __version__}
        return hashlib.sha256(json.dumps(settings, sort_keys=True).encode()).hexdigest()[:16]


def expand_inputs(inputs: Iterable[str]) -> list[Path]:
    """Files, folders (searched recursively for shape files) and glob patterns, as a sorted list of files.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> _ = (d / "a.off").write_text(""); _ = (d / "b.txt.bak").write_text("")
    >>> [p.name for p in expand_inputs([str(d)])]
    ['a.off']
    """
    suffixes = MESH_SUFFIXES + POINT_SUFFIXES
    found = set()
    for item in inputs:
        path = Path(item)
        if path.is_dir():
            found.update(p for p in path.rglob("*") if p.is_file() and p.suffix.lower() in suffixes)
        elif path.is_file():
            found.add(path)
        else:
            matches = [Path(p) for p in glob.glob(item, recursive=True)]
            if not matches:
                raise ParameterError(f"{item}: no such file, folder or matching pattern")
            found.update(p for p in matches if p.is_file())
    return sorted(found)


def ground_truth(path: Path) -> dict | None:
    """Symmetry ground truth found beside a shape: ``NAME.vts`` + ``NAME.sym.vts`` or ``FILE.symmetry.npz``."""
    sidecar = path.with_name(path.name + ".symmetry.npz")
    if sidecar.is_file():
        return {"symmetry": sidecar}
    a, b = path.with_suffix(".vts"), path.with_suffix(".sym.vts")
    if a.is_file() and b.is_file():
        return {"pairs": (a, b)}
    return None


def _existing_result(path: Path, out_dir: Path, params: BatchParams) -> dict | None:
    summary_path = out_dir / f"{path.stem}.json"
    if not all((out_dir / f"{path.stem}.{ext}").is_file() for ext in ("npz", "ply", "json")):
        return None
    try:
        summary = json.loads(summary_path.read_text())
    except (OSError, ValueError):
        return None
    return summary if summary.get("batch", {}).get("parameters_hash") == params.digest() else None


def process_one(path: Path, out_dir: Path, params: BatchParams, force: bool = False) -> dict:
    """Analyze one shape into ``out_dir``; return its summary row. Never raises for a bad shape."""
    from threadpoolctl import threadpool_limits

    start = time.perf_counter()
    row = {"shape": str(path), "name": path.stem}
    if not force:
        existing = _existing_result(path, out_dir, params)
        if existing is not None:
            return {**row, **existing["batch"]["row"], "status": "skipped"}
    try:
        with threadpool_limits(params.threads):
            row.update(_analyze_one(path, out_dir, params))
        row["status"] = "done"
    except (GisifError, MemoryError, OSError) as exc:
        row.update(status="failed", error=f"{type(exc).__name__}: {exc}".splitlines()[0])
    except Exception as exc:  # a bug or a library failure on this shape must not stop the batch
        row.update(status="failed", error=f"{type(exc).__name__}: {exc}".splitlines()[0],
                   traceback=traceback.format_exc(limit=5))
    row["seconds"] = time.perf_counter() - start
    return row


def _analyze_one(path: Path, out_dir: Path, params: BatchParams) -> dict:
    import numpy as np

    from ..analysis.pipeline import analyze, prepare
    from ..analysis.saved import write_analysis
    from ..experiments.evaluate import invariance_scores, listed_vertices, pair_maps
    from ..shapes.io import read_shape, read_symmetry, read_vts

    shapes, notes, _ = prepare(read_shape(path), params.analysis.k, components="largest")
    shape = shapes[0]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", GisifWarning)  # kept in the result's JSON
        analysis = analyze(shape, params=params.analysis)
    row = {"vertices": shape.n_vertices, "groups": len(analysis.groups), "timings": analysis.timings,
           "notes": notes}
    truth = ground_truth(path) if params.evaluate else None
    if truth is not None and shape.source_ids is None:
        known = np.ones(shape.n_vertices, dtype=bool)
        if "symmetry" in truth:
            maps = read_symmetry(truth["symmetry"])["perms"]
        else:
            a, b = read_vts(truth["pairs"][0]), read_vts(truth["pairs"][1])
            maps, known = pair_maps(a, b, shape.n_vertices), listed_vertices(a, b, shape.n_vertices)
        scores = invariance_scores(analysis.gisifs, analysis.spectrum.mass * known, maps)
        row["scores"] = {"invariance_max": scores["max"], "invariance_median": scores["median"]}
    extra = {"input": str(path), "batch": {"parameters_hash": params.digest(), "row": row}}
    write_analysis(analysis, out_dir, force=True, extra=extra)
    return row


def _limited_threads_env(threads: int) -> dict:
    previous = {name: os.environ.get(name) for name in THREAD_VARIABLES}
    for name in THREAD_VARIABLES:
        os.environ[name] = str(threads)
    return previous


def _restore_env(previous: dict) -> None:
    for name, value in previous.items():
        if value is None:
            os.environ.pop(name, None)
        else:
            os.environ[name] = value


def run(inputs: Iterable[str], out_dir: str | os.PathLike, params: BatchParams = BatchParams(),
        jobs: int | None = None, scheduler: str | None = None, dask_workers: int | None = None,
        force: bool = False, progress: Callable[[dict], None] | None = None) -> list[dict]:
    """Analyze every shape in ``inputs`` into ``out_dir``; write ``summary.csv`` and ``summary.json``.

    Parameters
    ----------
    inputs : files, folders or glob patterns
    out_dir : output folder
    params : BatchParams
    jobs : int, optional
        Local worker processes (default: one per CPU core); 1 runs in this process.
    scheduler : str, optional
        Address of an existing Dask distributed scheduler (``tcp://host:port``).
    dask_workers : int, optional
        Start a local Dask cluster with this many single-threaded worker processes.
    force : bool
        Redo shapes whose results exist.
    progress : callable, optional
        Called with each finished row.

    Returns
    -------
    list of dict
        One row per shape, in input order: ``status`` (done, skipped, failed), vertices,
        groups, timings, seconds, scores, error.
    """
    paths = expand_inputs(inputs)
    if not paths:
        raise ParameterError("no shape files found in the inputs")
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    report = progress or (lambda row: None)
    if scheduler or dask_workers:
        rows = _run_dask(paths, out_dir, params, force, scheduler, dask_workers, report)
    elif (jobs or os.cpu_count() or 1) == 1:
        rows = []
        for path in paths:
            rows.append(process_one(path, out_dir, params, force))
            report(rows[-1])
    else:
        rows = _run_pool(paths, out_dir, params, force, jobs or os.cpu_count(), report)
    write_summary(rows, out_dir)
    return rows


def _run_pool(paths, out_dir, params, force, jobs, report) -> list[dict]:
    import multiprocessing

    previous = _limited_threads_env(params.threads)
    try:
        pool = ProcessPoolExecutor(max_workers=jobs, mp_context=multiprocessing.get_context("spawn"))
    finally:
        _restore_env(previous)
    rows = {}
    with pool:
        futures = {pool.submit(process_one, path, out_dir, params, force): path for path in paths}
        for future in as_completed(futures):
            path = futures[future]
            try:
                rows[path] = future.result()
            except BrokenProcessPool:
                rows[path] = {"shape": str(path), "name": path.stem, "status": "failed",
                              "error": "the worker process died (out of memory?); rerun to retry"}
            report(rows[path])
    return [rows[p] for p in paths]


def _run_dask(paths, out_dir, params, force, scheduler, dask_workers, report) -> list[dict]:
    from distributed import Client, LocalCluster, as_completed as dask_completed

    cluster = None
    if scheduler:
        client = Client(scheduler)
    else:
        cluster = LocalCluster(n_workers=dask_workers, threads_per_worker=1, processes=True,
                               host="127.0.0.1", dashboard_address=None)
        client = Client(cluster)
    try:
        futures = client.map(process_one, paths, out_dir=out_dir, params=params, force=force, pure=False)
        index = {f.key: p for f, p in zip(futures, paths)}
        rows = {}
        for future in dask_completed(futures):
            path = index[future.key]
            try:
                rows[path] = future.result()
            except Exception as exc:  # a worker lost for good
                rows[path] = {"shape": str(path), "name": path.stem, "status": "failed",
                              "error": f"{type(exc).__name__}: {exc}"}
            report(rows[path])
        return [rows[p] for p in paths]
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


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
    with atomic_paths([out_dir / "summary.csv", out_dir / "summary.json"]) as (csv_path, json_path):
        csv_path.write_text(text.getvalue())
        json_path.write_text(to_json({"shapes": rows}))
