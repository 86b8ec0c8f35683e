"""Many shapes at once: a local process pool by default, a Dask cluster when one is given.

Each shape gets the outputs of ``gisif analyze`` and a manifest (``gisif.app.batch_files``).
A shape is skipped only while its manifest still matches, so an interrupted batch resumes where it
stopped and a changed input or a damaged result is recomputed (``row["redone"]`` says why). A failure on one
shape is recorded with its
reason and does not stop the others; Ctrl-C or SIGTERM stops the workers, keeps every
finished shape and writes the summary.
"""

from __future__ import annotations

import contextlib
import os
import re
import shutil
import signal
import tempfile
import threading
import time
import traceback
from collections.abc import Callable, Iterable
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, as_completed, wait
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path

from ..errors import GisifError, Interrupted, OutputExistsError, ParameterError, Text, named, template_of
from ..files import claim, write_json
from ..system import die_with_parent, environment, signals_deferred, stop_pool
from ..threads import THREAD_VARIABLES
from .batch_files import (FOREIGN, BatchParams, expand_inputs, ground_truth, left_out, manifest, result_paths,
                          stale_reason, write_summary)


def process_one(path: Path, out_dir: Path, params: BatchParams, force: bool = False, name: str | None = None) -> dict:
    """Analyze one shape into ``out_dir`` under ``name`` (default: its stem); return its summary row.

    Skipped when its manifest still matches (input, parameters, output checksums) and
    ``force`` is false; otherwise recomputed, with the reason in ``row["redone"]``.
    Never raises for a bad shape.
    """
    from .. import threads

    start = time.perf_counter()
    name = name or path.stem
    paths = result_paths(out_dir, name)
    row = {"shape": str(path), "name": name}
    reason, record = ("forced", None) if force else stale_reason(path, paths, params)
    if record is not None:
        _tidy(paths)
        return {**row, **record["row"], "status": "skipped"}
    if reason == FOREIGN:
        return {**row, "status": "failed", "seconds": time.perf_counter() - start,
                "error": Text(f"{paths['npz'].parent / Path(name).name}.* exist and no batch manifest describes them "
                              "(another command's results, or a batch killed by SIGKILL while it wrote them); pass "
                              f"{named('force', True)} to replace them, or another output folder")}
    if reason not in ("no results yet", "forced"):
        row["redone"] = reason
    try:
        with threads.blas_threads(params.threads):
            row.update(_analyze_one(path, paths, params))
        row["status"] = "done"
    except (GisifError, MemoryError, OSError) as exc:
        row.update(status="failed", error=Text(f"{type(exc).__name__}: {template_of(exc)}".splitlines()[0]))
    except Exception as exc:  # a bug or a library failure on this shape must not stop the batch
        row.update(status="failed", error=f"{type(exc).__name__}: {exc}".splitlines()[0],
                   traceback=traceback.format_exc(limit=5))
    row["seconds"] = time.perf_counter() - start
    return row


def _tidy(paths: dict[str, Path]) -> None:
    """Remove what a killed run left beside finished results (its free claims and stages), unless a run holds them."""
    with contextlib.suppress(OutputExistsError):
        with claim(paths.values(), force=True):
            pass


def _analyze_one(path: Path, paths: dict[str, Path], params: BatchParams) -> dict:
    """Analyze ``path`` into ``paths`` (``gisif.app.one_shape``, its largest component) under a claim on them and
    its manifest; its row: size, groups, timings, notes and, with ``params.evaluate``, the ground-truth scores."""
    from .one_shape import quiet_analysis, read_prepared, spectrum_cache_in, write_results

    outputs = [paths[ext] for ext in ("npz", "ply", "json", "manifest.json")]
    with claim(outputs, force=True, inputs=[path]):  # a concurrent batch on the same folder fails this shape
        paths["manifest.json"].unlink(missing_ok=True)  # the results below are not yet those it describes
        ready = read_prepared(path, params.analysis.k)
        shape = ready.shapes[0]
        # its GisifWarnings are kept in the result's JSON
        analysis = quiet_analysis(shape, params.analysis, spectrum_cache_in(params.cache), threads=params.threads)
        row = {"vertices": shape.n_vertices, "groups": len(analysis.groups), "timings": analysis.timings,
               "notes": ready.notes}
        truth = ground_truth(path) if params.evaluate else None
        if truth is not None and shape.source_ids is None:
            row["scores"] = _scores(analysis, truth)
        extra = {"input": str(path), "batch": {"parameters_hash": params.digest()}}
        write_results(analysis, paths["npz"].parent, force=True, extra=extra)  # the shape is named by its stem
        write_json(paths["manifest.json"], manifest(path, paths, params, row))
    return row


def _scores(analysis, truth: dict) -> dict[str, float]:
    """The GISIFs' invariance under the ground-truth maps ``truth`` (``gisif.app.batch_files.ground_truth``):
    the largest and median over the maps, on the vertices the truth lists."""
    import numpy as np

    from ..experiments.evaluate import invariance_scores, listed_vertices, pair_maps
    from ..shapes.io import read_symmetry, read_vts

    n = analysis.shape.n_vertices
    known = np.ones(n, dtype=bool)
    if "symmetry" in truth:
        maps = read_symmetry(truth["symmetry"], n, analysis.shape)["perms"]
    else:
        a, b = read_vts(truth["pairs"][0]), read_vts(truth["pairs"][1])
        maps, known = pair_maps(a, b, n), listed_vertices(a, b, n)
    scores = invariance_scores(analysis.gisifs, analysis.spectrum.mass * known, maps)
    return {"invariance_max": scores["max"], "invariance_median": scores["median"]}


def run(inputs: Iterable[str], out_dir: str | os.PathLike, params: BatchParams = BatchParams(),
        jobs: int | None = None, scheduler: str | None = None, dask_workers: int | None = None,
        force: bool = False, progress: Callable[[dict], None] | None = None) -> list[dict]:
    """Analyze every shape in ``inputs`` into ``out_dir``; write ``summary.csv`` and ``summary.json``.

    Parameters
    ----------
    inputs : files, folders or glob patterns
        A shape found in a folder writes ``out_dir/PATH-INSIDE-IT.*``, a file or pattern match ``out_dir/STEM.*``.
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
        groups, timings, seconds, scores, error, and ``redone`` (why earlier results were not reused).

    Raises
    ------
    gisif.errors.Interrupted
        On Ctrl-C or SIGTERM (as ``KeyboardInterrupt``): the workers are stopped, every finished
        shape is kept and the summary is written (unfinished shapes have status ``interrupted``).
    """
    _check_workers(jobs=jobs, dask_workers=dask_workers, threads=params.threads)
    named = expand_inputs(inputs, out_dir)
    if not named:
        inside = left_out(inputs, out_dir)["inside the output folder"]
        raise ParameterError(f"every shape file in the inputs ({inside}) lies inside the output folder {out_dir}, "
                             "which holds the batch's own results; pass an output folder outside the inputs"
                             if inside else "no shape files found in the inputs")
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    report = progress or (lambda row: None)
    rows: dict[Path, dict] = {}

    def finished(path: Path, row: dict) -> None:
        rows[path] = row
        report(row)

    try:
        if scheduler or dask_workers:
            _run_dask(named, out_dir, params, force, scheduler, dask_workers, finished)
        elif min(jobs or os.cpu_count() or 1, len(named)) == 1:
            for path, name in named.items():
                finished(path, process_one(path, out_dir, params, force, name))
        else:
            _run_pool(named, out_dir, params, force, min(jobs or os.cpu_count(), len(named)), finished)
    except KeyboardInterrupt as exc:
        rows.update(_kept_on_disk({p: n for p, n in named.items() if p not in rows}, out_dir, params))
        ordered = _in_order(named, rows)
        write_summary(ordered, out_dir)
        kept = sum(row["status"] in ("done", "skipped") for row in ordered)
        raise Interrupted(getattr(exc, "signum", signal.SIGINT),
                          f"{kept} of {len(ordered)} shapes finished and kept; summary in "
                          f"{out_dir / 'summary.csv'}; rerun to resume") from None
    ordered = _in_order(named, rows)
    write_summary(ordered, out_dir)
    return ordered


def _kept_on_disk(named: dict[Path, str], out_dir: Path, params: BatchParams) -> dict[Path, dict]:
    """Rows of shapes whose results a worker finished before the batch was stopped (their manifest matches)."""
    kept = {}
    for path, name in named.items():
        reason, record = stale_reason(path, result_paths(out_dir, name), params)
        if not reason:
            kept[path] = {"shape": str(path), "name": name, **record["row"], "status": "done"}
    return kept


def _check_workers(**counts) -> None:
    for argument, value in counts.items():
        if value is not None and (isinstance(value, bool) or not isinstance(value, int) or value < 1):
            raise ParameterError(f"{named(argument)} = {value!r} must be an integer >= 1")


def _in_order(named: dict[Path, str], rows: dict[Path, dict]) -> list[dict]:
    """The rows in input order; a shape without one is ``interrupted``."""
    return [rows.get(p, {"shape": str(p), "name": name, "status": "interrupted"}) for p, name in named.items()]


def _worker_setup(batch_pid: int) -> None:
    """Pool workers leave Ctrl-C to the batch, which stops them itself, and die with it (even by SIGKILL;
    ``gisif.system.die_with_parent``)."""
    die_with_parent(batch_pid, signal.SIGTERM)


def _run_pool(named, out_dir, params, force, jobs, finished) -> None:
    """The shapes on a pool of ``jobs`` processes. When a worker dies (killed, out of memory) the pool breaks:
    the shapes it had not finished are then run each in a process of its own (``_run_isolated``), so that only
    the shape whose process dies fails."""
    pool = _new_pool(jobs)
    try:
        with _spawning(params.threads):
            futures = {pool.submit(process_one, path, out_dir, params, force, name): path
                       for path, name in named.items()}
        left = []
        for future in as_completed(futures):
            try:
                finished(futures[future], future.result())
            except BrokenProcessPool:
                left.append(futures[future])
    except BaseException:
        stop_pool(pool)
        raise
    pool.shutdown()
    if left:
        _run_isolated({path: named[path] for path in named if path in left}, out_dir, params, force, jobs, finished)


def _run_isolated(named, out_dir, params, force, jobs, finished) -> None:
    """Each shape in a process of its own, ``jobs`` at a time; a process that dies fails its shape only."""
    waiting, running = list(named), {}
    try:
        while waiting or running:
            while waiting and len(running) < jobs:
                path = waiting.pop(0)
                pool = _new_pool(1)
                with _spawning(params.threads):
                    running[pool.submit(process_one, path, out_dir, params, force, named[path])] = (path, pool)
            done, _ = wait(running, return_when=FIRST_COMPLETED)
            for future in done:
                path, pool = running.pop(future)
                try:
                    row = future.result()
                except BrokenProcessPool:
                    row = {"shape": str(path), "name": named[path], "status": "failed",
                           "error": "its worker process died (killed, or out of memory?); rerun to retry"}
                pool.shutdown()
                finished(path, row)
    except BaseException:
        for _, pool in running.values():
            stop_pool(pool)
        raise


def _new_pool(jobs: int) -> ProcessPoolExecutor:
    """Spawned worker processes that die with the batch (started as work is submitted: ``_spawning``)."""
    import multiprocessing

    return ProcessPoolExecutor(max_workers=jobs, mp_context=multiprocessing.get_context("spawn"),
                               initializer=_worker_setup, initargs=(os.getpid(),))


@contextlib.contextmanager
def _spawning(threads: int):
    """Around submits, which start the pool's workers: Ctrl-C ignored during their start-up (``_sigint_ignored``),
    SIGTERM held back until they have their start-up data (``gisif.system.signals_deferred``), and ``threads``
    BLAS threads each (read when numpy loads in the new process)."""
    with _sigint_ignored(), signals_deferred(), environment(dict.fromkeys(THREAD_VARIABLES, str(threads))):
        yield


@contextlib.contextmanager
def _sigint_ignored():
    """Ctrl-C ignored in the block (spawned children inherit it until ``_worker_setup`` runs); the main thread only."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


#: A Dask scheduler address: ``PROTOCOL://HOST[:PORT]``.
SCHEDULER_ADDRESS = re.compile(r"^(tcp|tls|ws|wss|ucx|inproc)://[^\s/:]+(:\d{1,5})?$")
#: Seconds to wait for a Dask scheduler to answer.
CONNECT_SECONDS = 10


@contextlib.contextmanager
def _quiet_loggers(names: tuple[str, ...]):
    """The records of the loggers ``names`` and their children dropped for the block (each gets a ``NullHandler``
    and stops propagating; a child's records reach its parent's handlers whatever the parent's level), their
    handlers and propagation restored after it."""
    import logging

    loggers = [logging.getLogger(name) for name in names]
    kept = [(logger.handlers, logger.propagate) for logger in loggers]
    for logger in loggers:
        logger.handlers, logger.propagate = [logging.NullHandler()], False
    try:
        yield
    finally:
        for logger, (handlers, propagate) in zip(loggers, kept):
            logger.handlers, logger.propagate = handlers, propagate


def _dask_client(scheduler, dask_workers, out_dir: Path):
    """A client of the scheduler at ``scheduler``, or of a local cluster whose scratch folder is inside ``out_dir``
    (the batch writes nowhere else) and whose workers keep their shutdown notes to themselves."""
    import dask
    from distributed import Client, LocalCluster

    if not scheduler:
        scratch = Path(tempfile.mkdtemp(dir=out_dir, prefix=".dask-"))
        # "critical": a worker's heartbeat that meets a scheduler already gone at a stop logs an ERROR with a
        # traceback (seen beside two test suites); what fails in a worker reaches the summary as a failed row
        quiet = {"logging.distributed": "critical", "temporary-directory": str(scratch)}
        with dask.config.set(quiet), environment({"DASK_LOGGING__DISTRIBUTED": "critical",
                                                   "DASK_TEMPORARY_DIRECTORY": str(scratch)}):
            cluster = LocalCluster(n_workers=dask_workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                                   dashboard_address=None, local_directory=str(scratch))
            return Client(cluster), cluster, scratch
    if not SCHEDULER_ADDRESS.match(scheduler):
        raise ParameterError(f"{named('scheduler')} = {scheduler!r} is not an address such as tcp://host:8786")
    try:
        return Client(scheduler, timeout=CONNECT_SECONDS), None, None
    except (OSError, TimeoutError) as exc:
        raise ParameterError(f"nothing answered at {scheduler} within {CONNECT_SECONDS} s ({exc}); start the Dask "
                             "cluster or pass another address", arguments=("scheduler",)) from None


def _run_dask(named, out_dir, params, force, scheduler, dask_workers, finished) -> None:
    from distributed import as_completed as dask_completed

    # Dask's and tornado's own records (lost keys, cancelled callbacks of a stopped wait, teardown notes) are theirs,
    # not the user's: a shape whose worker is lost for good is a failed row of the summary
    with _quiet_loggers(("distributed", "tornado")):
        client, cluster, scratch = _dask_client(scheduler, dask_workers, out_dir)
        try:
            paths = list(named)
            each = [[value] * len(paths) for value in (out_dir, params, force)]
            futures = client.map(process_one, paths, *each, list(named.values()), pure=False)
            index = {f.key: p for f, p in zip(futures, paths)}
            for future in dask_completed(futures):
                path = index[future.key]
                try:
                    row = future.result()
                except Exception as exc:  # a worker lost for good
                    row = {"shape": str(path), "name": named[path], "status": "failed",
                           "error": f"{type(exc).__name__}: {exc}"}
                finished(path, row)
        finally:
            with contextlib.suppress(Exception):
                client.close()
                if cluster is not None:
                    cluster.close()
            if scratch is not None:
                shutil.rmtree(scratch, ignore_errors=True)
