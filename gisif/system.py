"""What the operating system says about this machine and process: cores, idle cores, memory and its limits.

The one place that reads /proc, rlimits and cgroups. The numerical layers never call it on their own
account: a library call computes with the resources it is given (``gisif.threads``), and only the
command line and batch runs ask this module how many cores are idle before they start.
"""

from __future__ import annotations

import os
import statistics
import time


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
