"""gisif.threads: the per-process core budget."""

import numpy as np

from gisif import threads


def test_budget_reads_the_idle_cores_at_most_once_a_second(monkeypatch):
    reads, clock = [], [100.0]
    monkeypatch.setattr(threads, "idle_cores", lambda: reads.append(1) or 2)
    monkeypatch.setattr(threads.time, "monotonic", lambda: clock[0])
    monkeypatch.setattr(threads, "_idle_read", None)
    monkeypatch.setattr(threads, "_budget", None)
    assert [threads.budget() for _ in range(50)] == [2] * 50 and len(reads) == 1
    clock[0] += 2 * threads.IDLE_COUNT_SECONDS
    assert threads.budget() == 2 and len(reads) == 2  # a stale count is read again
    threads.set_budget(3)
    assert threads.budget() == 3 and len(reads) == 2


def test_own_running_threads_are_counted():
    import os
    import threading

    if not os.path.isdir("/proc/self/task"):
        return
    done = threading.Event()

    def busy():  # a product in C (GIL released): this thread stays running or runnable
        a = np.random.default_rng(0).standard_normal((600, 600))
        while not done.is_set():
            a @ a

    worker = threading.Thread(target=busy)
    worker.start()
    try:
        seen = max(threads._own_running() for _ in range(200))
    finally:
        done.set()
        worker.join()
    assert seen >= 2


def test_point_maps_do_not_depend_on_the_budget(monkeypatch):
    from gisif.analysis.pipeline import analyze
    from gisif.symmetry.pointmaps import point_map
    from gisif.synthetic import creature

    c = creature(1)
    spectrum = analyze(c.shape, k=30).spectrum
    C = np.linalg.qr(np.random.default_rng(0).standard_normal((8, 8)))[0]
    maps = []
    for count in (1, 2):
        monkeypatch.setattr(threads, "_budget", count)
        maps.append(point_map(spectrum, C, workers=threads.budget()))  # the k-d tree's queries on 1 and 2 threads
    assert np.array_equal(*maps)
