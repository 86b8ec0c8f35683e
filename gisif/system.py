"""What gisif asks of the operating system about its own processes: children that die with their parent, and
pools stopped at once.

Worker processes (spectrum slices, batch workers) must never outlive the run that started them: a run killed
with SIGKILL cannot stop them itself, so each worker asks the kernel (Linux ``prctl(PR_SET_PDEATHSIG)``) to be
killed when its parent dies; a run stopped by a signal terminates its workers at once instead of waiting for
their work (``stop_pool``).
"""

from __future__ import annotations

import os
import signal

#: Linux's prctl option that sends a signal to a process when its parent dies.
PR_SET_PDEATHSIG = 1
#: Seconds to wait for a stopped worker, and then for the pool's manager thread.
STOP_SECONDS = 5.0


def die_with_parent(parent_pid: int, signum: int = signal.SIGKILL) -> None:
    """In a child process: be sent ``signum`` when the parent dies (Linux), and exit now if it already has.

    The child also leaves Ctrl-C to its parent, which stops it, and ends at once on SIGTERM (a forked
    child would otherwise inherit the parent's handler, which runs only when the child's numerical code
    returns to Python). Elsewhere than Linux no death signal is set up; a child then ends when it next
    finds its parent's pipes closed.

    Examples
    --------
    >>> import multiprocessing
    >>> child = multiprocessing.get_context("fork").Process(target=die_with_parent, args=(os.getpid(),))
    >>> child.start(); child.join(); child.exitcode
    0
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    try:
        import ctypes

        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signum)
    except (OSError, AttributeError):
        pass
    if os.getppid() != parent_pid:  # the parent died before the line above ran
        os._exit(1)


def stop_pool(pool) -> None:
    """Terminate a ``ProcessPoolExecutor``'s worker processes at once (``shutdown`` alone would wait for their work).

    The pool's manager thread is waited for (at most ``STOP_SECONDS``) once the workers are gone: it then
    ends at once, and no longer races the interpreter's exit hook, which otherwise may write to the
    wake-up pipe the thread is closing (CPython 3.11: "Exception ignored ... Bad file descriptor" at exit).
    """
    processes = list((pool._processes or {}).values())  # the executor has no public handle on them
    manager = pool._executor_manager_thread
    for process in processes:
        process.terminate()
    for process in processes:
        process.join(timeout=STOP_SECONDS)
        if process.is_alive():
            process.kill()
            process.join(timeout=STOP_SECONDS)
    pool.shutdown(wait=False, cancel_futures=True)
    if manager is not None:
        manager.join(timeout=STOP_SECONDS)
