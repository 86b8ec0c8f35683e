"""The runner: parsed options turned into an analysis (``gisif.app.one_shape``: read, prepare, analyze with the
spectrum cache), with the commands' progress, estimates, notes and warnings on stderr. The numerical modules come
with it: a command imports it once its options are checked and its outputs claimed."""

from __future__ import annotations

import contextlib
import sys
import time
from collections.abc import Callable

from ...analysis.result import Analysis
from ...shapes.shape import Shape
from ...spectral.cache import CacheWarning, SpectrumCache, default_cache_dir
from ...spectral.spectrum import available_memory_bytes, estimate_solver_bytes, estimate_solver_seconds, solver_of
from ...threads import stage_threads
from ...symmetry.inputs import SymmetryContext
from ..one_shape import quiet_analysis, read_prepared, spectrum_cache_in
from .arguments import params_from, refine_k_of
from .messages import for_cli

#: Meshes at least this large show the analysis stages on stderr as they run (smaller ones take < 2 s).
PROGRESS_VERTICES = 20_000
#: Solves estimated to take longer or need more print their estimate first.
LARGE_SECONDS, LARGE_BYTES = 60.0, 2 * 2**30


def stage_cores(args, stage: str) -> int:
    """The threads of ``stage`` in this command (``gisif.threads.stage_threads`` of ``args.cores``, ``--threads``
    where given)."""
    return stage_threads(stage, args.cores, args.asked)


def symmetry_context(args, progress) -> SymmetryContext:
    """The symmetry tools' context: the command's progress callback and the symmetry stage's threads."""
    return SymmetryContext(progress=progress, workers=stage_cores(args, "symmetry"))


def spectrum_cache(args) -> SpectrumCache | None:
    """The on-disk spectrum cache, or None with ``--no-cache``."""
    return spectrum_cache_in(None if args.no_cache else default_cache_dir())


@contextlib.contextmanager
def stages(args, name: str, always: bool = True):
    """A progress line on stderr (tqdm) that shows the stage running and the time spent; yields its callback.
    Where stderr is not a terminal (a log file, a pipe), one line per stage with the seconds since the start, so
    that a log reads as a list of stages and not as one line of carriage returns.

    Off with ``--quiet``, and with ``always=False`` unless the command works on a shape of at least
    ``PROGRESS_VERTICES`` vertices (``name`` is then the shape).
    """
    from tqdm import tqdm

    if not (args.quiet or not always) and not _is_terminal(sys.stderr):
        start = time.perf_counter()

        def logged(stage: str) -> None:
            print(f"{name}: {stage} ({time.perf_counter() - start:.1f} s)", file=sys.stderr, flush=True)
        yield logged
        return
    with tqdm(desc=name, bar_format="{desc} [{elapsed}]", file=sys.stderr, disable=args.quiet or not always,
              leave=False, mininterval=0.5) as bar:
        def report(stage: str) -> None:
            bar.set_description_str(f"{name}: {stage}", refresh=False)
            bar.update()
        yield report


def _is_terminal(stream) -> bool:
    try:
        return stream is not None and stream.isatty()
    except (AttributeError, ValueError):  # a replaced or closed stream
        return False


def print_estimate(n: int, k: int) -> None:
    """A note with the solve's estimated memory and time, when it is large (``LARGE_SECONDS``, ``LARGE_BYTES``);
    none for a ``k`` the analysis refuses (``k >= n``)."""
    if k >= n:
        return
    seconds, need = estimate_solver_seconds(n, k), estimate_solver_bytes(n, k)
    if seconds > LARGE_SECONDS or need > LARGE_BYTES:
        have = available_memory_bytes()
        room = "" if have is None else f" of {have / 2**30:.1f} GiB available"
        print(f"note: k = {k} eigenpairs of {n} vertices: roughly {need / 2**30:.1f} GiB{room} and "
              f"{seconds / 60:.0f} min (estimates); Ctrl-C stops", file=sys.stderr, flush=True)


def analyze_with_options(shape, args, solve_k: int | None = None) -> Analysis:
    """``analyze`` with the command's options, the spectrum cache, progress and warnings on stderr; ``solve_k``:
    eigenpairs to solve with the analysis's (a symmetry command's ``--refine-k``: one solve for both)."""
    params = params_from(args)
    print_estimate(shape.n_vertices, max(params.k + 1, solve_k or 0))
    with stages(args, shape.name, shape.n_vertices >= PROGRESS_VERTICES) as progress:
        # GisifWarnings printed once, below, in the command's words; CacheWarnings one line each (``gisif.app.cli``)
        analysis = quiet_analysis(shape, params, spectrum_cache(args), progress, solve_k, shown=(CacheWarning,),
                                  threads=stage_cores(args, solver_of(shape.n_vertices)))
    for warning in analysis.warnings:
        print(f"warning: {for_cli(warning)}", file=sys.stderr)
    return analysis


def read_and_analyze(args, check: Callable[[Shape], None] | None = None, refine: bool = False) -> Analysis:
    """Read ``args.shape``, keep its largest component, and analyze it with the options (``analyze_with_options``).

    The command claims its output files before (``claim_outputs``: a refusal comes before anything is read);
    ``check(shape)`` checks what needs the shape (source ids, ground truth) after it is read and before it is
    analyzed. ``refine``: solve the eigenpairs of ``--refine-k`` (checked against the shape, ``refine_k_of``) with
    the analysis's, in one solve (a symmetry command's).
    """
    ready = read_prepared(args.shape, params_from(args).k, as_points=args.as_points)
    shape = ready.shapes[0]
    solve_k = refine_k_of(args, shape.n_vertices) if refine else None
    if check is not None:
        check(shape)
    print_notes(ready.notes)
    return analyze_with_options(shape, args, solve_k)


def print_notes(notes: list[str]) -> None:
    """What preparing the shape did (the notes of ``gisif.app.one_shape.Prepared``): a ``note:`` line each on stderr."""
    for note in notes:
        print(f"note: {for_cli(note)}", file=sys.stderr)
