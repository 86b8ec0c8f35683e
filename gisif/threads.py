"""How many cores the numerical stages use: a per-process budget, the idle cores by default.

Measured on the 2-core development machine (docs/experiments/end_to_end.md): BLAS threads
inside Lanczos (ARPACK's orthogonalization, one vector at a time) and inside k-means buy
nothing and cost 2-3x when another process competes for the cores; a second core pays
when it runs a second spectrum slice (``gisif.spectral.slicing``). So the solver runs its
slices in up to ``budget()`` processes of one BLAS thread each, and the command's other
stages run with ``budget()`` BLAS threads.
"""

from __future__ import annotations

import os
from contextlib import contextmanager

_budget: int | None = None


def machine_cores() -> int:
    """Cores this process may run on (its CPU affinity, else ``os.cpu_count()``)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


def idle_cores() -> int:
    """Cores not kept busy by other processes: ``machine_cores()`` less the rounded 1-minute load, at least 1.

    Examples
    --------
    >>> 1 <= idle_cores() <= machine_cores()
    True
    """
    try:
        load = os.getloadavg()[0]
    except (AttributeError, OSError):
        load = 0.0
    return max(1, min(machine_cores(), machine_cores() - int(load + 0.5)))


def set_budget(threads: int | None) -> None:
    """Fix the number of cores for this process (``None``: ``idle_cores()`` when asked)."""
    global _budget
    _budget = None if threads is None else max(1, int(threads))


def budget() -> int:
    """The cores the numerical stages may use (``set_budget``, else ``idle_cores()``)."""
    return _budget if _budget is not None else idle_cores()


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
