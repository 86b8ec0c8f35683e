"""What gisif asks of the operating system: cores, idle cores, memory and its limits, and worker processes that
die with their parent.

The one place that reads /proc, rlimits and cgroups. The numerical layers never call the probes on
their own account: a library call computes with the resources it is given (``gisif.threads``), and
only the command line and batch runs ask how many cores are idle before they start.

Worker processes (spectrum slices, batch workers) must never outlive the run that started them: a run killed
with SIGKILL cannot stop them itself, so each worker asks the kernel (Linux ``prctl(PR_SET_PDEATHSIG)``) to be
killed when its parent dies; a run stopped by a signal terminates its workers at once instead of waiting for
their work (``stop_pool``); ``descendants`` and ``alive`` let a check see that none is left.
"""

from __future__ import annotations

import contextlib
import os
import signal
import statistics
import threading
import time
from pathlib import Path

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


def descendants(pid: int) -> set[int]:
    """Every live process below ``pid``.

    Examples
    --------
    >>> import os
    >>> os.getpid() in descendants(1) or os.getppid() == 0
    True
    """
    parents = {}
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            parents[int(stat.parent.name)] = int(stat.read_text().rsplit(")", 1)[1].split()[1])
        except (OSError, ValueError, IndexError):
            continue
    found, frontier = set(), {pid}
    while frontier:
        frontier = {child for child, parent in parents.items() if parent in frontier} - found
        found |= frontier
    return found


def alive(pids) -> list[int]:
    """The processes of ``pids`` that still run (zombies do not).

    Examples
    --------
    >>> import os
    >>> alive([os.getpid()]) == [os.getpid()]
    True
    """
    running = []
    for pid in pids:
        try:
            state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
        except OSError:
            continue
        if state != "Z":
            running.append(pid)
    return running


@contextlib.contextmanager
def signals_deferred(signums=(signal.SIGTERM,)):
    """Hold back ``signums`` during the block and deliver them after it, to the handlers that were in place.

    For moments a signal must not cut in two, such as starting a worker process (a parent stopped while it
    hands a new process its start-up data leaves that process to fail on a half-read pipe). In the main
    thread only (elsewhere the block runs as it is: only the main thread has signal handlers).

    Examples
    --------
    >>> got = []
    >>> previous = signal.signal(signal.SIGUSR1, lambda received, frame: got.append(received))
    >>> with signals_deferred([signal.SIGUSR1]):
    ...     os.kill(os.getpid(), signal.SIGUSR1)
    ...     held_back = not got
    >>> _ = signal.signal(signal.SIGUSR1, previous)
    >>> held_back, got == [signal.SIGUSR1]
    (True, True)
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    held: list[int] = []
    previous = {signum: signal.signal(signum, lambda received, frame: held.append(received)) for signum in signums}
    try:
        yield
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)
        for signum in dict.fromkeys(held):
            os.kill(os.getpid(), signum)


@contextlib.contextmanager
def environment(variables: dict[str, str]):
    """Environment variables set for the block (libraries loaded and processes started in it read them), then as
    they were. The environment is the process's: for a command's own process, not for library code.

    Examples
    --------
    >>> with environment({"GISIF_EXAMPLE": "1"}):
    ...     os.environ["GISIF_EXAMPLE"]
    '1'
    >>> "GISIF_EXAMPLE" in os.environ
    False
    """
    previous = {name: os.environ.get(name) for name in variables}
    os.environ.update(variables)
    try:
        yield
    finally:
        for name, value in previous.items():
            if value is None:
                os.environ.pop(name, None)
            else:
                os.environ[name] = value


def machine_cores() -> int:
    """Cores this process may run on (its CPU affinity, else ``os.cpu_count()``).

    Examples
    --------
    >>> machine_cores() >= 1
    True
    """
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


def others_running(samples: int = 5, interval: float = 0.002) -> float | None:
    """Threads of other processes running or runnable now (median of a few reads of /proc/stat's
    ``procs_running`` less this process's own running threads, such as BLAS threads still spinning
    after a product), or None where /proc is missing."""
    counts = []
    for i in range(samples):
        try:
            with open("/proc/stat", "rb") as fh:
                line = next(line for line in fh if line.startswith(b"procs_running"))
            counts.append(max(0, int(line.split()[1]) - own_running()))
        except (OSError, StopIteration, ValueError, IndexError):
            return None
        if i + 1 < samples:
            time.sleep(interval)
    return float(statistics.median(counts))


def own_running() -> int:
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
    others = others_running()
    if others is None:
        try:
            others = os.getloadavg()[0]
        except (AttributeError, OSError):
            others = 0.0
    return max(1, min(machine_cores(), machine_cores() - int(others + 0.5)))


def available_memory_bytes() -> int | None:
    """Memory this process may still allocate, or None when unknown.

    The least of the machine's ``MemAvailable``, the room left under the process's
    ``RLIMIT_AS`` and ``RLIMIT_DATA`` (``ulimit -v``, ``ulimit -d``) and under its cgroup's
    memory limit (v2 ``memory.max``, v1 ``memory.limit_in_bytes``).

    Examples
    --------
    >>> available_memory_bytes() is None or available_memory_bytes() > 0
    True
    """
    known = [room for room in (_machine_available(), _rlimit_room(), _cgroup_room()) if room is not None]
    return max(min(known), 0) if known else None


def _machine_available() -> int | None:
    try:
        return _proc_field("/proc/meminfo", "MemAvailable:")
    except OSError:
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return None


def _proc_field(path: str, name: str) -> int | None:
    """A ``NAME: VALUE kB`` field of a /proc file, in bytes."""
    with open(path) as fh:
        for line in fh:
            if line.startswith(name):
                return int(line.split()[1]) * 1024
    return None


def _rlimit_room() -> int | None:
    """Room left under RLIMIT_AS (against the address space used) and RLIMIT_DATA (against the data segment)."""
    try:
        import resource
    except ImportError:
        return None
    rooms = []
    for limit, used in ((resource.RLIMIT_AS, "VmSize:"), (resource.RLIMIT_DATA, "VmData:")):
        soft = resource.getrlimit(limit)[0]
        if soft == resource.RLIM_INFINITY:
            continue
        try:
            rooms.append(soft - (_proc_field("/proc/self/status", used) or 0))
        except OSError:
            rooms.append(soft)
    return min(rooms) if rooms else None


def _cgroup_room() -> int | None:
    """Room left under this process's cgroup memory limit (v2, else v1), or None without one."""
    try:
        with open("/proc/self/cgroup") as fh:
            lines = fh.read().splitlines()
    except OSError:
        return None
    for line in lines:
        _, controllers, path = line.split(":", 2)
        if controllers == "":
            room = _limit_room(f"/sys/fs/cgroup{path}", "memory.max", "memory.current")
        elif "memory" in controllers.split(","):
            room = _limit_room(f"/sys/fs/cgroup/memory{path}", "memory.limit_in_bytes", "memory.usage_in_bytes")
        else:
            continue
        if room is not None:
            return room
    return None


def _limit_room(folder: str, limit_file: str, usage_file: str) -> int | None:
    try:
        with open(os.path.join(folder, limit_file)) as fh:
            limit = fh.read().strip()
        with open(os.path.join(folder, usage_file)) as fh:
            usage = int(fh.read().strip())
    except (OSError, ValueError):
        return None
    if limit == "max" or not limit.isdigit() or int(limit) >= 2**60:  # v1 writes "no limit" as a huge number
        return None
    return int(limit) - usage
