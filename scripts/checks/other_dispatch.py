"""Print the environment that runs numpy and OpenBLAS on other kernels than this CPU's defaults.

``make test-portable`` (and CI) runs the numerics-sensitive tests a second time under it, so a
test that depends on the last bits of floating-point output fails here and not on a user's
machine. Only what this CPU has can be switched off (numpy refuses to disable a feature that it
did not find): on an AVX-512 CPU numpy's AVX-512 kernels (``X86_V4``, ``AVX512_ICL``,
``AVX512_SPR``), else its AVX2 ones (``X86_V3``); OpenBLAS takes the Haswell kernel, or Sandybridge
when it already runs Haswell's (an ``OPENBLAS_CORETYPE`` set before is respected as the default).

Examples
--------
$ python scripts/checks/other_dispatch.py
NPY_DISABLE_CPU_FEATURES=X86_V4,AVX512_ICL,AVX512_SPR OPENBLAS_CORETYPE=Haswell
"""

from __future__ import annotations

import os

AVX512 = ("X86_V4", "AVX512_ICL", "AVX512_SPR")
AVX2 = ("X86_V3",)


def numpy_features() -> set[str]:
    """The CPU features numpy found on this machine."""
    from numpy._core._multiarray_umath import __cpu_features__

    return {name for name, found in __cpu_features__.items() if found}


def openblas_kernel() -> str:
    """The kernel OpenBLAS runs by default here (``OPENBLAS_CORETYPE`` if set)."""
    if os.environ.get("OPENBLAS_CORETYPE"):
        return os.environ["OPENBLAS_CORETYPE"]
    from threadpoolctl import threadpool_info

    kernels = [pool.get("architecture", "") for pool in threadpool_info() if pool.get("internal_api") == "openblas"]
    return kernels[0] if kernels else ""


def other_dispatch() -> dict[str, str]:
    """Environment variables that select kernels other than the defaults."""
    found = numpy_features()
    disable = [name for name in AVX512 if name in found] or [name for name in AVX2 if name in found]
    env = {"NPY_DISABLE_CPU_FEATURES": ",".join(disable)} if disable else {}
    env["OPENBLAS_CORETYPE"] = "Sandybridge" if openblas_kernel().lower() == "haswell" else "Haswell"
    return env


if __name__ == "__main__":
    import numpy  # noqa: F401  (threadpoolctl sees the OpenBLAS that numpy loads)

    print(" ".join(f"{key}={value}" for key, value in other_dispatch().items()))
