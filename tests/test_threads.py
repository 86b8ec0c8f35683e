"""gisif.threads and gisif.system: cores as arguments (one by default) and what the OS says about the machine."""

import json
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from gisif import system, threads
from gisif.threads import THREAD_VARIABLES

from .runs import ROOT


def test_a_library_call_uses_one_core_unless_told(monkeypatch):
    import gisif
    from gisif.symmetry.inputs import SymmetryContext

    monkeypatch.setattr(system, "idle_cores", lambda: 8)  # the idle cores are not the library's business
    assert SymmetryContext().threads() == 1 and SymmetryContext(workers=3).threads() == 3
    state = [name for name, value in vars(threads).items()
             if not name.startswith("__") and isinstance(value, (list, dict, set))]
    assert state == []  # no mutable state: no budget to set (the policy is a read-only mapping)
    with pytest.raises(gisif.ParameterError, match="threads"):
        gisif.analyze(gisif.synthetic.sphere(1).shape, k=5, threads=0)


def test_own_running_threads_are_counted():
    import threading

    if not os.path.isdir("/proc/self/task"):
        pytest.skip("no /proc")
    done = threading.Event()

    def busy():  # a product in C (GIL released): this thread stays running or runnable
        a = np.random.default_rng(0).standard_normal((600, 600))
        while not done.is_set():
            a @ a

    worker = threading.Thread(target=busy)
    worker.start()
    try:
        seen = max(system.own_running() for _ in range(200))
    finally:
        done.set()
        worker.join()
    assert seen >= 2


def test_idle_cores_leave_out_other_running_processes(monkeypatch):
    monkeypatch.setattr(system, "machine_cores", lambda: 4)
    monkeypatch.setattr(system, "others_running", lambda: 3.0)
    assert system.idle_cores() == 1
    monkeypatch.setattr(system, "others_running", lambda: 9.0)
    assert system.idle_cores() == 1  # never below one
    monkeypatch.setattr(system, "others_running", lambda: None)
    monkeypatch.setattr(system.os, "getloadavg", lambda: (0.4, 0.0, 0.0))
    assert system.idle_cores() == 4


def _analysis_arrays():
    from gisif.analysis.pipeline import analyze
    from gisif.synthetic import star

    a = analyze(star(1).shape, k=40)
    return [a.spectrum.eigenvalues, a.spectrum.eigenvectors, a.groups, a.gisifs, a.sfe]


def test_a_library_analysis_gives_the_same_bits_on_an_idle_and_a_busy_machine(monkeypatch):
    """Results must not depend on the machine's load: the same analysis with the OS reporting every core idle,
    then with a real competing process and the OS reporting every core busy, equal bit for bit."""
    monkeypatch.setattr(system, "others_running", lambda: 0.0)
    idle = _analysis_arrays()
    competitor = subprocess.Popen([sys.executable, "-c", "while True: pass"])
    try:
        monkeypatch.setattr(system, "others_running", lambda: float(system.machine_cores()))
        busy = _analysis_arrays()
    finally:
        competitor.kill()
        competitor.wait()
    assert all(np.array_equal(a, b) for a, b in zip(idle, busy))


def test_point_maps_do_not_depend_on_the_threads():
    from gisif.analysis.pipeline import analyze
    from gisif.symmetry.maps.pointmaps import point_map
    from gisif.synthetic import creature

    c = creature(1)
    spectrum = analyze(c.shape, k=30).spectrum
    C = np.linalg.qr(np.random.default_rng(0).standard_normal((8, 8)))[0]
    maps = []
    for count in (1, 2):
        maps.append(point_map(spectrum, C, workers=count))  # the exhaustive search on 1 and 2 threads
    assert np.array_equal(*maps)


def test_the_exhaustive_search_gives_the_same_bits_on_any_number_of_threads(monkeypatch):
    """``nearest_rows`` shares fixed blocks of queries among its threads: the same products, the same map (and
    the true nearest neighbours), on 1 to 3 threads and on more threads than blocks; below ``POOLED_BLOCKS``
    blocks it runs on the caller's thread."""
    from concurrent.futures import ThreadPoolExecutor

    from scipy.spatial import cKDTree

    from gisif.symmetry.maps import pointmaps

    pools = []

    class CountedPool(ThreadPoolExecutor):
        def __init__(self, count):
            pools.append(count)
            super().__init__(count)

    monkeypatch.setattr(pointmaps, "ThreadPoolExecutor", CountedPool)
    rng = np.random.default_rng(3)
    points, queries = rng.standard_normal((700, 40)), rng.standard_normal((900, 40))
    truth = cKDTree(points).query(queries)[1]
    for block in (50, 900 // pointmaps.POOLED_BLOCKS):  # 18 blocks; exactly POOLED_BLOCKS
        found = [pointmaps.nearest_rows(queries, points, block=block, workers=count) for count in (1, 2, 3, 8)]
        assert all(np.array_equal(f, truth) for f in found)
    assert pools == [2, 3, 8, 2, 3, 4]  # a pool of at most one thread per block
    assert np.array_equal(pointmaps.nearest_rows(queries[:60], points, block=50, workers=2), truth[:60])
    assert len(pools) == 6  # two blocks: no pool


def test_the_sign_patterns_rank_alike_on_any_number_of_threads():
    from gisif.analysis.pipeline import analyze
    from gisif.symmetry.maps.signs import plausible_patterns
    from gisif.synthetic import creature

    spectrum = analyze(creature(1).shape, k=20).spectrum
    ids = np.arange(len(spectrum.mass))
    one, two = (plausible_patterns(spectrum, 4, ids, 5, workers=count) for count in (1, 2))
    assert np.array_equal(one[0], two[0]) and np.array_equal(one[1], two[1])


def test_a_point_map_within_one_sample_is_the_map_between_two_copies_of_it():
    from gisif.analysis.pipeline import analyze
    from gisif.symmetry.maps.pointmaps import point_map
    from gisif.synthetic import creature

    c = creature(1)
    spectrum = analyze(c.shape, k=20).spectrum
    C = np.linalg.qr(np.random.default_rng(1).standard_normal((10, 10)))[0]
    ids = np.arange(0, c.shape.n_vertices, 2)
    assert np.array_equal(point_map(spectrum, C, ids, ids), point_map(spectrum, C, ids, ids.copy()))


def test_the_threads_module_is_reached_from_the_package_as_the_readme_shows():
    import subprocess
    import sys

    code = "import gisif; print(gisif.threads.blas_threads.__name__)"
    assert subprocess.run([sys.executable, "-c", code], capture_output=True, text=True).stdout.strip() == "blas_threads"


def test_each_stage_takes_its_measured_threads_unless_asked():
    """The command line's default: what each stage measured fastest with, never more than the free cores;
    ``--threads N`` is N for every stage."""
    assert threads.stage_threads("arpack", free=2) == 2 and threads.stage_threads("arpack", free=1) == 1
    assert threads.stage_threads("lanczos", free=2) == 1 and threads.stage_threads("other", free=16) == 1
    assert threads.stage_threads("symmetry", free=16) == 2 and threads.stage_threads("symmetry", free=1) == 1
    assert threads.stage_threads("symmetry", free=2, asked=1) == 1
    assert set(threads.STAGE_THREADS) >= {"arpack", "lanczos", "lapack-dense", "symmetry", "other"}


@pytest.mark.parametrize("asked", [None, 1])
def test_the_commands_thread_limit_reaches_libraries_loaded_after_it(asked):
    """A command imports numpy only after it has claimed its outputs, inside its thread budget: the budget must
    limit the BLAS loaded then (it did not, and ``gisif symmetries --threads 1`` ran 23 s instead of 3 s beside two
    busy processes: its small SVDs on two spinning OpenBLAS threads)."""
    script = textwrap.dedent(f"""
        import argparse, json, sys
        assert "numpy" not in sys.modules
        from gisif.app.cli import _thread_budget
        with _thread_budget(argparse.Namespace(threads={asked}, command="symmetries")):
            import numpy, scipy.linalg
            from threadpoolctl import threadpool_info
            print(json.dumps([pool["num_threads"] for pool in threadpool_info()]))
    """)
    env = {k: v for k, v in os.environ.items() if k not in THREAD_VARIABLES}
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120,
                          env={**env, "PYTHONPATH": str(ROOT)})
    assert done.returncode == 0, done.stderr
    counts = json.loads(done.stdout)
    assert counts and set(counts) == {1}
