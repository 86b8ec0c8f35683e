"""Benchmark: what a user waits for — whole processes, `gisif analyze` against peer scripts (issue 22).

Every row is one fresh process, timed from its start to its exit (wall seconds; peak resident
memory of the process and its children together, sampled every 0.1 s from /proc), on FAUST shape 000
Loop-subdivided to 20k, 80k and 320k vertices
(written once to ``--work`` as OFF), k = 100:

- ``gisif``: ``gisif analyze MESH --k 100 --no-cache --out DIR`` (default outputs: npz, PLY, JSON),
  with its per-stage seconds (read, check, operators, spectrum, groups, gisifs, embedding, write;
  ``start-up`` is the rest: interpreter, imports, argument parsing);
- ``gisif-1thread``: the same under ``OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 --threads 1``;
- ``scipy``: ``igl.read_triangle_mesh``, ``cotmatrix``, ``massmatrix`` (Voronoi), ``eigsh(σ = −1e-8)``;
- ``pyfm``: ``pyFM.mesh.TriMesh(path).process(k=100)``;
- ``lapy``: ``lapy.Solver(TriaMesh.read_off(path), lump=True).eigs(k=100)``.

``--modes idle,busy``: ``busy`` repeats everything with ``--competitors`` (default 2, issue 37's load) competing
CPU-bound processes (Python busy loops) running. With the shared shapes present it also times ``gisif analyze``,
``gisif mirror`` and ``gisif evaluate --pairs`` (every pair) on faust_000 and the two slowest shapes of
``bench_symmetry.py``, each process with an empty spectrum cache (issue 19's timing targets; issue 39's: the mirror
at most 2.5× the analysis of the same shape).
Each row reports the ratio of the fastest peer's wall time to its own (> 1: faster than every
peer). Within a repeat the methods run one after another in an order that rotates with the repeat, so that over five
repeats each runs first once. Results: ``benchmarks/end_to_end.{csv,json}``. Nothing is asserted; timings are reported.

Run: ``python scripts/bench/bench_end_to_end.py [--sizes 20k,80k,320k] [--modes idle,busy] [--competitors 2]
[--repeats 1] [--no-symmetry]``.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # scripts/: common.py

from common import FAUST_000, ROOT, SHARED, experiment_parser, mesh_arguments, mesh_file, rotated, write_rows

K = 100

PEERS = {
    "scipy": ("import sys, igl, scipy.sparse.linalg as sla\n"
              "V, F = igl.read_triangle_mesh(sys.argv[1])\n"
              "L = -igl.cotmatrix(V, F)\n"
              "M = igl.massmatrix(V, F, igl.MASSMATRIX_TYPE_VORONOI)\n"
              "sla.eigsh(L, int(sys.argv[2]), M, sigma=-1e-8)\n"),
    "pyfm": ("import sys\nfrom pyFM.mesh import TriMesh\n"
             "TriMesh(sys.argv[1]).process(k=int(sys.argv[2]), verbose=False)\n"),
    "lapy": ("import sys\nfrom lapy import Solver, TriaMesh\n"
             "Solver(TriaMesh.read_off(sys.argv[1]), lump=True).eigs(k=int(sys.argv[2]))\n"),
}
ONE_THREAD = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


def tree_rss_mib(pid: int) -> float:
    """Resident memory of ``pid`` and all its descendants now (MiB, from /proc; 0 where /proc is missing)."""
    children: dict[int, list[int]] = {}
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
            children.setdefault(int(fields[1]), []).append(int(stat.parent.name))
        except (OSError, IndexError, ValueError):
            continue
    total, todo = 0, [pid]
    while todo:
        current = todo.pop()
        todo += children.get(current, [])
        try:
            total += int(Path(f"/proc/{current}/statm").read_text().split()[1]) * os.sysconf("SC_PAGE_SIZE")
        except (OSError, IndexError, ValueError):
            continue
    return total / 2**20


def timed_process(command: list[str], env: dict | None = None) -> tuple[float, float, int]:
    """(wall seconds, peak resident MiB of the process and its children together, exit status) of one process
    from start to exit; the memory is sampled every 0.1 s."""
    with tempfile.TemporaryFile() as errors:
        start = time.perf_counter()
        process = subprocess.Popen(command, env={**os.environ, **(env or {})}, stdout=subprocess.DEVNULL,
                                   stderr=errors)
        peak = 0.0
        while True:
            pid, status, usage = os.wait4(process.pid, os.WNOHANG)
            if pid:
                break
            peak = max(peak, tree_rss_mib(process.pid))
            time.sleep(0.1)
        wall = time.perf_counter() - start
        code = process.returncode = os.waitstatus_to_exitcode(status)
        if code:
            errors.seek(0)
            sys.stderr.write(errors.read().decode(errors="replace")[-2000:])
    return wall, max(peak, usage.ru_maxrss / 1024), code


def gisif_row(path: Path, out: Path, env: dict | None, extra: list[str]) -> dict:
    summary = out / "summary.json"
    command = [sys.executable, "-m", "gisif", "analyze", str(path), "--k", str(K), "--no-cache", "--out", str(out),
               "--force", "--quiet", f"--json={summary}", *extra]
    wall, peak, status = timed_process(command, env)
    row = {"seconds": wall, "peak_rss_mib": peak, "status": status}
    if status == 0:
        shape = json.loads(summary.read_text())["shapes"][0]
        stages = shape["stage_seconds"]
        row.update({f"stage_{name}": value for name, value in stages.items()})
        row["stage_start_up"] = wall - sum(stages.values())
        row["solver"] = shape.get("parameters", {}).get("solver", {}).get("solver")
        row["output_mib"] = sum(Path(f).stat().st_size for f in shape["outputs"].values()) / 2**20
    return row


def peer_row(name: str, path: Path) -> dict:
    wall, peak, status = timed_process([sys.executable, "-c", PEERS[name], str(path), str(K)])
    return {"seconds": wall, "peak_rss_mib": peak, "status": status}


METHODS = ("gisif", "gisif-1thread", *PEERS)


def method_row(method: str, path: Path, out: Path) -> dict:
    if method == "gisif":
        return gisif_row(path, out / "gisif", None, [])
    if method == "gisif-1thread":
        return gisif_row(path, out / "gisif1", ONE_THREAD, ["--threads", "1"])
    return peer_row(method, path)


def measure(size: str, path: Path, mode: str, out: Path, repeat: int = 0) -> list[dict]:
    """One row per method, run in the order ``rotated(METHODS, repeat)`` (every method first once in 5 repeats)."""
    rows = [{"method": method, **method_row(method, path, out)} for method in rotated(list(METHODS), repeat)]
    fastest_peer = min(r["seconds"] for r in rows if r["method"] in PEERS and r["status"] == 0)
    for row in rows:
        row.update(size=size, mode=mode, speedup_vs_fastest_peer=fastest_peer / row["seconds"])
        row["loadavg"] = Path("/proc/loadavg").read_text().strip() if Path("/proc/loadavg").exists() else ""
    return rows


SYMMETRY_SHAPES = ("faust_000", "tosca_cat3", "tosca_victoria2")  # the FAUST reference and the two slowest of
# bench_symmetry (they need the second, orientation-constrained refinement)


def symmetry_rows(mode: str, work: Path) -> list[dict]:
    """``gisif analyze``, ``gisif mirror`` and ``gisif evaluate --pairs`` (all pairs) as whole processes, each with
    an empty spectrum cache (both solves, k = 100 and the refinement's 200, included); the mirror's and the
    evaluation's rows say how many times the analysis of the same shape they took (``times_analyze``; issue 39's
    target for the mirror: at most 2.5)."""
    rows = []
    for name in SYMMETRY_SHAPES:
        mesh, truth = SHARED / "meshes" / f"{name}.off", SHARED / "symmetry" / name
        commands = {"analyze": ["analyze", str(mesh), "--out", str(work / f"{name}.analysis")],
                    "mirror": ["mirror", str(mesh), "--out", str(work / f"{name}.mirror.npz")],
                    "evaluate": ["evaluate", str(mesh), "--pairs", f"{truth}.vts", f"{truth}.sym.vts",
                                 "--out", str(work / f"{name}.scores.json")]}
        analyze_seconds = None
        for command, arguments in commands.items():
            with tempfile.TemporaryDirectory() as cache:
                wall, peak, status = timed_process([sys.executable, "-m", "gisif", *arguments, "--force", "--quiet"],
                                                   {"GISIF_CACHE_DIR": cache})
            if command == "analyze":
                analyze_seconds = wall if status == 0 else None
            times = wall / analyze_seconds if status == 0 and analyze_seconds else None
            rows.append({"method": f"gisif {command}", "size": name, "mode": mode, "seconds": wall,
                         "peak_rss_mib": peak, "status": status, "times_analyze": times})
            print(f"{mode:4} {name:>16} {command:>9} {wall:7.2f} s {peak:7.0f} MiB  "
                  + (f"{times:.2f}× analyze" if times else f"status {status}"), flush=True)
    return rows


def main() -> None:
    parser = experiment_parser(__doc__, ROOT / "benchmarks")
    mesh_arguments(parser, "20k,80k,320k")
    parser.add_argument("--modes", default="idle,busy", help="idle and/or busy (competing CPU-bound processes)")
    parser.add_argument("--competitors", type=int, default=2, help="competing processes in busy mode (default 2)")
    parser.add_argument("--repeats", type=int, default=1,
                        help="rounds of every method, in rotated order (default 1; 5 puts each first once)")
    parser.add_argument("--symmetry", action=argparse.BooleanOptionalAction, default=True,
                        help="also time gisif analyze, mirror and evaluate on three shared 5k shapes, once per mode "
                             "(default on)")
    args = parser.parse_args()
    args.work.mkdir(parents=True, exist_ok=True)
    rows = []
    for mode in args.modes.split(","):
        competitors = [subprocess.Popen([sys.executable, "-c", "while True: pass"])
                       for _ in range(args.competitors if mode == "busy" else 0)]
        try:
            for size in args.sizes.split(","):
                path = mesh_file(size, args.work)
                for repeat in range(args.repeats):
                    for row in measure(size, path, mode, args.work, repeat):
                        rows.append({**row, "repeat": repeat})
                        print(f"{mode:4} {size:>5} {row['method']:>13} {row['seconds']:7.2f} s "
                              f"{row['peak_rss_mib']:7.0f} MiB  x{row['speedup_vs_fastest_peer']:.2f} "
                              f"(load {row['loadavg'][:14]})", flush=True)
                    write_rows(rows, args.out, "end_to_end")
            if args.symmetry and FAUST_000.exists():
                rows += symmetry_rows(mode, args.work)
                write_rows(rows, args.out, "end_to_end")
        finally:
            for competitor in competitors:
                competitor.kill()
                competitor.wait()
    write_rows(rows, args.out, "end_to_end")


if __name__ == "__main__":
    main()
