"""gisif.threads: the per-process core budget."""

import numpy as np

from gisif import threads


def test_budget_reads_the_idle_cores_at_most_once_a_second(monkeypatch):
    reads = []
    monkeypatch.setattr(threads, "idle_cores", lambda: reads.append(1) or 2)
    monkeypatch.setattr(threads, "_idle_read", None)
    threads.set_budget(None)
    assert [threads.budget() for _ in range(50)] == [2] * 50 and len(reads) == 1
    monkeypatch.setattr(threads, "_idle_read", (threads.time.monotonic() - 2 * threads.IDLE_COUNT_SECONDS, 1))
    assert threads.budget() == 2 and len(reads) == 2  # a stale count is read again
    threads.set_budget(3)
    try:
        assert threads.budget() == 3 and len(reads) == 2
    finally:
        threads.set_budget(None)


def test_point_maps_do_not_depend_on_the_budget():
    from gisif.analysis.pipeline import analyze
    from gisif.symmetry.mirror import point_map
    from gisif.synthetic import creature

    c = creature(1)
    spectrum = analyze(c.shape, k=30).spectrum
    C = np.linalg.qr(np.random.default_rng(0).standard_normal((30, 30)))[0]  # far from any symmetry: ties matter
    maps = []
    for count in (1, 2):
        threads.set_budget(count)
        try:
            maps.append(point_map(spectrum, C))
        finally:
            threads.set_budget(None)
    assert np.array_equal(*maps)
