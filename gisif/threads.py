"""How many cores a numerical stage uses: always what its caller passes (``workers``/``threads`` arguments, a
``gisif.symmetry.inputs.SymmetryContext``), one by default, so a library call gives the same bits on an idle and
on a busy machine. The command line gives each stage its count once (``stage_threads``: ``--threads`` where given,
else what the stage measured fastest with, at most the cores idle when it starts: ``gisif.system.idle_cores``);
``blas_threads`` limits BLAS/OpenMP inside a stage.
"""

from __future__ import annotations

from contextlib import contextmanager
from types import MappingProxyType

from .system import environment

#: The threads each stage measured fastest with, whole processes on the 2-core development machine, FAUST 000 at 5k,
#: 20k and 80k vertices (docs/experiments/threads.md): the ARPACK eigensolve took 0.87× the time on two threads at 20k
#: (where it ran then; now below 12k, and at 9k 0.41 s on two against 0.59 s on one: scripts/checks/
#: check_solver_crossover.py); the block Lanczos eigensolve and the rest were slower on two BLAS threads (``analyze``
#: at 80k 1.35×, ``mirror`` 1.68×, ``symmetries`` 2.8×, whose small products a second BLAS thread only slows). The
#: symmetry tools' count is not the BLAS's (that stays one): it is the threads of their nearest-neighbour searches,
#: which share fixed blocks of queries (``gisif.symmetry.maps.pointmaps.nearest_rows``) or k-d tree queries, the
#: same maps on any count; on two, ``gisif mirror`` of FAUST 000 took 0.89× and ``gisif symmetries`` 0.82× the time
#: (whole processes, paired; docs/experiments/threads.md).
STAGE_THREADS = MappingProxyType({"arpack": 2, "lanczos": 1, "lapack-dense": 1, "symmetry": 2, "other": 1})


#: The environment variables BLAS and OpenMP libraries take their thread count from when they load.
THREAD_VARIABLES = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


def stage_threads(stage: str, free: int, asked: int | None = None) -> int:
    """The threads of a stage (a key of ``STAGE_THREADS``): ``asked`` where the user said how many (``--threads``),
    else what the stage measured fastest with, never more than the ``free`` cores.

    Examples
    --------
    >>> stage_threads("arpack", free=8), stage_threads("arpack", free=1), stage_threads("lanczos", free=8)
    (2, 1, 1)
    >>> stage_threads("lanczos", free=8, asked=4)
    4
    """
    return asked if asked else max(1, min(free, STAGE_THREADS[stage]))


@contextmanager
def blas_threads(count: int):
    """Run the block with at most ``count`` BLAS/OpenMP threads (threadpoolctl).

    Examples
    --------
    >>> import numpy as np
    >>> with blas_threads(1):
    ...     float((np.ones((4, 4)) @ np.ones(4))[0])
    4.0
    """
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=max(1, int(count))):
        yield


@contextmanager
def process_threads(count: int):
    """At most ``count`` BLAS/OpenMP threads in the block for the whole process: in the libraries loaded now
    (``blas_threads``) and in those that load during the block, and processes it starts (``THREAD_VARIABLES``; a
    command imports numpy and scipy only after it has claimed its outputs, when ``threadpoolctl`` alone would find
    nothing to limit). For a command's own process: the environment is shared by all its threads.

    Examples
    --------
    >>> import os
    >>> with process_threads(1):
    ...     os.environ["OPENBLAS_NUM_THREADS"]
    '1'
    """
    with environment(dict.fromkeys(THREAD_VARIABLES, str(max(1, int(count))))), blas_threads(count):
        yield
