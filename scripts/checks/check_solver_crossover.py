"""Check: where the block Lanczos solver overtakes ARPACK (``gisif.spectral.spectrum.LANCZOS_MIN_VERTICES``).

A body subdivided once by Loop (FAUST 000, chosen on; TOSCA horse 0, checked on: about 20k vertices) and
decimated by quadric edge collapse (pymeshlab) to about 9k, 12k and 16k vertices; on each, ``eigenpairs(L, s,
101, method=M, workers=W)`` in a fresh process per run (factorization and certificate included), the runs of
one mesh interleaved: ``lanczos`` on one thread and ``arpack`` on two and on one (``gisif.threads.STAGE_THREADS``:
what each gets idle, and ARPACK under load). Reported: median, min and max seconds of ``--repeats`` runs.
Results: ``benchmarks/solver_crossover.{csv,json}``; see docs/experiments/implementation_choices.md.

Run: ``python scripts/checks/check_solver_crossover.py [--shapes faust_000,tosca_horse0] [--repeats 5]``.
"""

from __future__ import annotations

import statistics
import subprocess
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # scripts/: common.py

from common import ROOT, experiment_parser, mesh_file, work_argument, write_rows

K = 101
RUNS = (("lanczos", 1), ("arpack", 2), ("arpack", 1))
FACES = (18_000, 24_000, 32_000)  # about 9k, 12k and 16k vertices, and the subdivided mesh itself (about 20k)
SOLVE = ("import sys, time\n"
         "from gisif.shapes.io import read_shape\n"
         "from gisif.spectral.operators import laplace_beltrami\n"
         "from gisif.spectral.spectrum import eigenpairs\n"
         "L, s = laplace_beltrami(read_shape(sys.argv[1]))\n"
         "start = time.perf_counter()\n"
         f"eigenpairs(L, s, {K}, method=sys.argv[2], workers=int(sys.argv[3]))\n"
         "print(time.perf_counter() - start)\n")


def meshes(stem: str, work: Path) -> list[Path]:
    """``stem`` Loop-subdivided once (``mesh_file``) and decimated to each of ``FACES``, as OFF files in ``work``
    (written once)."""
    import pymeshlab

    subdivided = mesh_file("20k", work, stem)
    paths = []
    for faces in FACES:
        path = work / f"{stem}_{faces}f.off"
        if not path.exists():
            meshset = pymeshlab.MeshSet()
            meshset.load_new_mesh(str(subdivided))
            meshset.meshing_decimation_quadric_edge_collapse(targetfacenum=faces, preservetopology=True)
            meshset.save_current_mesh(str(path))
        paths.append(path)
    return paths + [subdivided]


def solve_seconds(path: Path, method: str, workers: int) -> float:
    """Seconds of one ``eigenpairs`` call in a fresh process."""
    done = subprocess.run([sys.executable, "-c", SOLVE, str(path), method, str(workers)], check=True,
                          capture_output=True, text=True)
    return float(done.stdout.split()[-1])


def main() -> None:
    parser = experiment_parser(__doc__, ROOT / "benchmarks")
    work_argument(parser)
    parser.add_argument("--shapes", default="faust_000,tosca_horse0", help="comma-separated stems of ../shared")
    parser.add_argument("--repeats", type=int, default=5, help="runs of each solver per mesh (default 5)")
    args = parser.parse_args()
    args.work.mkdir(parents=True, exist_ok=True)
    rows = []
    for stem in args.shapes.split(","):
        for path in meshes(stem, args.work):
            vertices = int(path.read_text().split(maxsplit=2)[1])
            seconds = {run: [] for run in RUNS}
            for _ in range(args.repeats):
                for run in RUNS:
                    seconds[run].append(solve_seconds(path, *run))
            for (method, workers), times in seconds.items():
                rows.append({"shape": stem, "vertices": vertices, "method": method, "threads": workers,
                             "median_s": statistics.median(times), "min_s": min(times), "max_s": max(times)})
                print(rows[-1], flush=True)
    write_rows(rows, args.out, "solver_crossover")


if __name__ == "__main__":
    main()
