"""One shape to result files, the path ``gisif analyze``, ``gisif demo`` and ``gisif batch`` share: the file read and
made analyzable (repair, components), the names of its result files (to claim before the long work), the analysis
with the spectrum cache, its warnings kept in the result, and the results written.

Callers keep what is theirs: the CLI its printing, claims held until the command ends and JSON summary; batch
its claim with the manifest, ground-truth scores and failure isolation. Nothing here prints: progress goes to a
callback and warnings stay in ``Analysis.warnings``.
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from ..analysis.params import Params
from ..analysis.pipeline import analyze, prepare
from ..analysis.result import Analysis
from ..analysis.saved import write_analysis
from ..errors import GisifWarning
from ..shapes.io import read_shape
from ..shapes.shape import Shape
from ..spectral.cache import SpectrumCache


@dataclass(frozen=True)
class Prepared:
    """A shape file read and made analyzable (``read_prepared``).

    Attributes
    ----------
    shapes : list of Shape
        The shape, its largest component or each component (``gisif.analysis.pipeline.prepare``).
    notes : list of str
        What was done to it, for the user.
    repair : dict or None
        The repair report (``gisif.shapes.repair.repair``), None without ``repair``.
    seconds : dict
        ``{"read": ..., "check": ...}``: reading the file, and checking, repairing and splitting it.
    """

    shapes: list[Shape]
    notes: list[str]
    repair: dict | None
    seconds: dict[str, float]


def read_prepared(path: Path, k: int, as_points: bool = False, repair: bool = False,
                  components: str = "largest") -> Prepared:
    """Read the shape file ``path`` and make it analyzable for ``k`` eigenpairs.

    Parameters
    ----------
    path : Path
        A mesh or point cloud file (``gisif.shapes.io.read_shape``).
    k : int
        Components with too few vertices for ``k`` eigenpairs are left out (and said so).
    as_points : bool
        Read a mesh file as the point cloud of its vertices.
    repair : bool
        Repair the mesh first (pymeshlab).
    components : {"largest", "all"}
        Of a shape with several connected components, analyze the largest or each one.

    Examples
    --------
    >>> import tempfile
    >>> from gisif.shapes.io import write_mesh
    >>> from gisif.synthetic import sphere
    >>> file = Path(tempfile.mkdtemp()) / "ball.off"
    >>> write_mesh(file, sphere(2).shape)
    >>> ready = read_prepared(file, k=10)
    >>> [s.name for s in ready.shapes], ready.notes, sorted(ready.seconds)
    (['ball'], [], ['check', 'read'])
    """
    start = time.perf_counter()
    shape = read_shape(path, as_points=as_points)
    read = time.perf_counter()
    shapes, notes, report = prepare(shape, k, repair, components)
    return Prepared(shapes, notes, report, {"read": read - start, "check": time.perf_counter() - read})


def spectrum_cache_in(folder: str | Path | None) -> SpectrumCache | None:
    """The spectrum cache in ``folder``; None (no cache) when ``folder`` is None.

    Examples
    --------
    >>> spectrum_cache_in(None) is None
    True
    """
    return None if folder is None else SpectrumCache(folder)


def quiet_analysis(shape: Shape, params: Params, cache: SpectrumCache | None = None,
                   progress: Callable[[str], None] | None = None, solve_k: int | None = None,
                   shown: tuple[type[Warning], ...] = (), threads: int = 1) -> Analysis:
    """``gisif.analysis.pipeline.analyze`` with its ``GisifWarning`` kept in ``Analysis.warnings`` and not issued.

    ``shown``: warning categories (e.g. ``gisif.spectral.cache.CacheWarning``) issued all the same, every time;
    ``threads``: the eigensolve's BLAS threads.

    Examples
    --------
    >>> import numpy as np
    >>> from gisif.synthetic import sphere
    >>> ball = sphere(3).shape
    >>> cap = ball.subset(np.flatnonzero(ball.V[:, 2] > 0))  # a hemisphere: its boundary is warned about
    >>> [w.split(" (")[0] for w in quiet_analysis(cap, Params(k=20)).warnings]
    ['sphere: 46 boundary edges']
    """
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", GisifWarning)
        for category in shown:
            warnings.simplefilter("always", category)
        return analyze(shape, params=params, cache=cache, progress=progress, solve_k=solve_k, threads=threads)


def write_results(analysis: Analysis, out_dir: Path, force: bool = False, extra: dict | None = None,
                  formats: tuple[str, ...] = ("ply",), float32: bool = False,
                  compressed: bool = False) -> tuple[dict[str, Path], float]:
    """Write the result files of ``analysis`` (``gisif.analysis.saved.write_analysis``, the same arguments);
    return them and the seconds it took.

    Examples
    --------
    >>> import tempfile
    >>> from gisif.synthetic import sphere
    >>> paths, seconds = write_results(quiet_analysis(sphere(2).shape, Params(k=10)), Path(tempfile.mkdtemp()))
    >>> from gisif.analysis.layout import result_files
    >>> [p.name for p in paths.values()] == [p.name for p in result_files(Path("."), ["sphere"])], seconds > 0
    (True, True)
    """
    start = time.perf_counter()
    paths = write_analysis(analysis, out_dir, force=force, extra=extra, formats=formats, float32=float32,
                           compressed=compressed)
    return paths, time.perf_counter() - start
