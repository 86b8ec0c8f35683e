"""How many cores the numerical stages use: a per-process budget, the idle cores by default.

Measured on the 2-core development machine (docs/experiments/end_to_end.md): on idle cores a
second BLAS thread makes one Lanczos run 1.4-1.5x faster, about what two spectrum slices in
two processes give (``gisif.spectral.slicing``); with another process competing for the
cores, BLAS threads beyond the idle cores cost 2-3x. So the budget is the idle cores (a command
counts them when it starts; library calls when asked, at most once a second; this process's own
running threads are not counted): large
spectra run as that many slices of one BLAS thread each, everything else with that many BLAS
threads and k-d tree queries (k-means always with one).
"""

from __future__ import annotations

import os
import statistics
import time
from contextlib import contextmanager

_budget: int | None = None

#: How long an idle-core count stays valid for ``budget()`` (reading it takes about 10 ms).
IDLE_COUNT_SECONDS = 1.0

_idle_read: tuple[float, int] | None = None  # (when, idle cores)


def machine_cores() -> int:
    """Cores this process may run on (its CPU affinity, else ``os.cpu_count()``)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


def _others_running(samples: int = 5, interval: float = 0.002) -> float | None:
    """Threads of other processes running or runnable now (median of a few reads of /proc/stat's
    ``procs_running`` less this process's own running threads, such as BLAS threads still spinning
    after a product), or None where /proc is missing."""
    counts = []
    for i in range(samples):
        try:
            with open("/proc/stat", "rb") as fh:
                line = next(line for line in fh if line.startswith(b"procs_running"))
            counts.append(max(0, int(line.split()[1]) - _own_running()))
        except (OSError, StopIteration, ValueError, IndexError):
            return None
        if i + 1 < samples:
            time.sleep(interval)
    return float(statistics.median(counts))


def _own_running() -> int:
    """This process's threads in state R (running or runnable), at least 1 (the caller)."""
    running = 0
    for task in os.listdir("/proc/self/task"):
        try:
            with open(f"/proc/self/task/{task}/stat", "rb") as fh:
                running += fh.read().rsplit(b")", 1)[1].split()[0] == b"R"
        except (OSError, IndexError):
            continue
    return max(1, running)


def idle_cores() -> int:
    """Cores not kept busy by other processes now: ``machine_cores()`` less the running threads of other
    processes (``/proc/stat``; elsewhere the rounded 1-minute load, which lags by a minute), at least 1.

    Examples
    --------
    >>> 1 <= idle_cores() <= machine_cores()
    True
    """
    others = _others_running()
    if others is None:
        try:
            others = os.getloadavg()[0]
        except (AttributeError, OSError):
            others = 0.0
    return max(1, min(machine_cores(), machine_cores() - int(others + 0.5)))


def set_budget(threads: int | None) -> None:
    """Fix the number of cores for this process (``None``: ``idle_cores()`` when asked)."""
    global _budget
    _budget = None if threads is None else max(1, int(threads))


def budget() -> int:
    """The cores the numerical stages may use (``set_budget``, else ``idle_cores()``, read at most once in
    ``IDLE_COUNT_SECONDS``: inner loops may ask often)."""
    global _idle_read
    if _budget is not None:
        return _budget
    now = time.monotonic()
    if _idle_read is None or now - _idle_read[0] > IDLE_COUNT_SECONDS:
        _idle_read = (now, idle_cores())
    return _idle_read[1]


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
