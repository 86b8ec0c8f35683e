"""How many cores a numerical stage uses: always what its caller passes (``workers``/``threads`` arguments, a
``gisif.symmetry.inputs.SymmetryContext``), one by default, so a library call gives the same bits on an idle and
on a busy machine. The command line decides the count once (``--threads``, else the cores idle when it starts:
``gisif.system.idle_cores``) and passes it on; ``blas_threads`` limits BLAS/OpenMP inside a stage. Measured on the
2-core development machine: docs/experiments/end_to_end.md.
"""

from __future__ import annotations

from contextlib import contextmanager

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
