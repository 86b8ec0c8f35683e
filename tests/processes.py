"""Which processes run below a process, read from /proc (for the no-orphans checks of the fault suite)."""

from __future__ import annotations

from pathlib import Path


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
