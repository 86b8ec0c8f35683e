"""How many cores the numerical stages use: a per-process budget, one core unless the caller says more.

A library call computes with what it is given, so it gives the same bits on an idle and on a busy
machine: the budget is 1 until ``set_budget`` raises it. The command line sets it to ``--threads``
or to the cores idle when the command starts (``gisif.system.idle_cores``), a batch worker to its
``--threads``; ``gisif.spectral.spectrum.eigenpairs`` and the k-d tree queries take their default
from it. Measured on the 2-core development machine (docs/experiments/end_to_end.md): with another
process competing for the cores, BLAS threads beyond the idle cores cost 2–3×; so the numerical stages
run with the budget's BLAS threads and k-d tree queries (k-means always with one).
"""

from __future__ import annotations

from contextlib import contextmanager

_budget: int | None = None


def set_budget(threads: int | None) -> None:
    """Fix the number of cores for this process (``None``: back to one)."""
    global _budget
    _budget = None if threads is None else max(1, int(threads))


def budget() -> int:
    """The cores the numerical stages may use: what ``set_budget`` fixed, else 1.

    Examples
    --------
    >>> budget()
    1
    """
    return 1 if _budget is None else _budget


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
