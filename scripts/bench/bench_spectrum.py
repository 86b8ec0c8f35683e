"""Benchmark: the Laplace–Beltrami eigensolve of gisif against scipy, pyFM and LaPy, on the same meshes.

For every mesh size each method runs in its own fresh process (so peak memory is its own):

- ``gisif``: ``gisif.spectral.spectrum.eigenpairs(workers=2)`` (block shift-invert Lanczos with partial
  reorthogonalization, CHOLMOD factor via cholespy; one solve), certified complete by an eigenvalue count (one
  sparse LDLᵀ); its rows also give the uncertified solve's seconds, the certification's seconds and their ratio
  (``certify_fraction``);
- ``gisif-single``: the same as one run on one core (``workers=1``, the library's default);
- ``gisif-arpack``: ``eigenpairs(workers=1, method="arpack")``, gisif's ARPACK path on the same factor;
- ``scipy``: plain ``scipy.sparse.linalg.eigsh(L, k, M=S, sigma=σ, tol=0)`` (SuperLU) on gisif's matrices;
- ``pyfm``: ``pyFM.mesh.TriMesh(V, F).process(k)`` (its own cotangent matrices, eigsh σ = −0.01);
- ``lapy``: ``lapy.Solver(TriaMesh(V, F), lump=True).eigs(k)`` (its own FEM matrices).

Reported per run: wall time of the solve, peak resident memory, the max relative residual
‖Lφ − λSφ‖/‖Lφ‖ (j ≥ 1) on the method's own matrices, the max eigenvalue difference relative
to λ_max against gisif's result, and each method's speed ratio to the fastest peer.

Meshes: ../shared/data/meshes/bunny.obj (28k vertices) and FAUST shape 000 refined by Loop
subdivision (20k, 80k, 320k, 1.3M vertices). ``make bench`` runs the small sizes; pass
``--sizes 20k,80k,320k,1.3M`` for all. Results go to ``benchmarks/STEM.csv`` and ``.json``
(``--stem``, default ``spectrum``), with the fitted exponent of time against vertices per method.
Timings are reported, never asserted.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import resource
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # scripts/: common.py

import numpy as np

from common import ROOT, SHARED, SIZES, subdivided

METHODS = ("gisif", "gisif-single", "gisif-arpack", "scipy", "pyfm", "lapy")
#: ``eigenpairs`` arguments of the gisif rows.
GISIF_ROWS = {"gisif": {"workers": 2}, "gisif-single": {"workers": 1},
              "gisif-arpack": {"workers": 1, "method": "arpack"}}


def load_mesh(name: str):
    """``(V, F)`` of the shared bunny or of FAUST 000 subdivided (``name`` a key of ``SIZES``)."""
    if name == "bunny":
        from gisif.shapes.io import read_shape

        shape = read_shape(SHARED / "meshes" / "bunny.obj")
        return shape.V, shape.F
    return subdivided(name)


def relative_residuals(L, mass, values, vectors):
    LX = L @ vectors
    R = LX - (mass[:, None] * vectors) * values
    return np.linalg.norm(R[:, 1:], axis=0) / np.linalg.norm(LX[:, 1:], axis=0)


def run_method(method: str, name: str, k: int) -> dict:
    """Solve once in this process; return the measurements."""
    import scipy.sparse as sp
    import scipy.sparse.linalg as sla

    from gisif.spectral.operators import laplace_beltrami
    from gisif.shapes.shape import Shape
    from gisif.spectral.spectrum import eigenpairs

    V, F = load_mesh(name)
    L, mass = laplace_beltrami(Shape(V, F))
    start = time.perf_counter()
    certificate = {}
    if method.startswith("gisif"):
        spec = eigenpairs(L, mass, k, **GISIF_ROWS[method])
        values, vectors, own = spec.eigenvalues, spec.eigenvectors, (L, mass)
        certificate = {"solve_seconds": spec.info["seconds"], "certify_seconds": spec.info["certify_seconds"],
                       "certify_fraction": spec.info["certify_seconds"] / spec.info["seconds"],
                       "filled": spec.info["filled"], "solver": spec.info["solver"]}
    elif method == "scipy":
        sigma = -1e-2 * 4 * np.pi / mass.sum()
        values, vectors = sla.eigsh(L, k=k, M=sp.diags(mass, format="csc"), sigma=sigma, which="LM", tol=0)
        own = (L, mass)
    elif method == "pyfm":
        from pyFM.mesh import TriMesh

        mesh = TriMesh(V, F).process(k=k, intrinsic=False)
        values, vectors = mesh.eigenvalues, mesh.eigenvectors
        own = (mesh.W, np.asarray(mesh.A.diagonal()))
    elif method == "lapy":
        from lapy import Solver, TriaMesh

        solver = Solver(TriaMesh(V, F), lump=True)
        values, vectors = solver.eigs(k=k)
        own = (solver.stiffness, np.asarray(solver.mass.diagonal()))
    seconds = time.perf_counter() - start
    order = np.argsort(values)
    values, vectors = values[order], vectors[:, order]
    np.save(f"/tmp/gisif-bench-{method}-{name}-{k}.npy", values)
    return {
        "mesh": name, "vertices": len(V), "k": k, "method": method, "seconds": seconds,
        "peak_rss_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
        "max_relative_residual": float(relative_residuals(*own, values, vectors).max()),
        **certificate,
    }


def load_average() -> str:
    """/proc/loadavg as it reads now (the load a timing ran under), or '' where it is missing."""
    try:
        return Path("/proc/loadavg").read_text().strip()
    except OSError:
        return ""


def threads_report() -> list[str]:
    from threadpoolctl import threadpool_info

    return [f"{i['filepath'].rsplit('/', 1)[-1]}: {i['num_threads']} threads" for i in threadpool_info()]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default="bunny,20k,80k", help="comma-separated: bunny, 20k, 80k, 320k, 1.3M")
    parser.add_argument("--k", type=int, default=100)
    parser.add_argument("--methods", default=",".join(METHODS))
    parser.add_argument("--extra", default="80k:300", help="extra SIZE:K runs, comma-separated ('' for none)")
    parser.add_argument("--out", type=Path, default=ROOT / "benchmarks")
    parser.add_argument("--stem", default="spectrum", help="output file names STEM.csv, STEM.json (default spectrum)")
    parser.add_argument("--worker", nargs=3, metavar=("METHOD", "MESH", "K"), help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.worker:
        method, name, k = args.worker
        print(json.dumps(run_method(method, name, int(k))))
        return
    runs = [(name, args.k) for name in args.sizes.split(",") if name]
    runs += [(item.split(":")[0], int(item.split(":")[1])) for item in args.extra.split(",") if item]
    rows = []
    for name, k in runs:
        for method in args.methods.split(","):
            done = subprocess.run([sys.executable, __file__, "--worker", method, name, str(k)],
                                  capture_output=True, text=True)
            if done.returncode != 0:
                rows.append({"mesh": name, "k": k, "method": method, "error": done.stderr.strip().splitlines()[-1]})
            else:
                rows.append(json.loads(done.stdout.strip().splitlines()[-1]))
            rows[-1]["loadavg"] = load_average()
            print(json.dumps(rows[-1]), flush=True)
        add_comparisons([r for r in rows if r["mesh"] == name and r["k"] == k])
    write_tables(rows, args.out, args.stem, scaling_exponents(rows, args.k))


def scaling_exponents(rows: list[dict], k: int) -> dict[str, float]:
    """Per method, the slope of log(seconds) against log(vertices) over the subdivided FAUST sizes at ``k``."""
    exponents = {}
    for method in dict.fromkeys(r["method"] for r in rows):
        runs = [r for r in rows if r["method"] == method and r["mesh"] in SIZES and r["k"] == k and "seconds" in r]
        if len(runs) >= 2:
            x, y = np.log([r["vertices"] for r in runs]), np.log([r["seconds"] for r in runs])
            exponents[method] = float(np.polyfit(x, y, 1)[0])
    return exponents


def add_comparisons(rows: list[dict]) -> None:
    ok = [r for r in rows if "seconds" in r]
    peers = [r["seconds"] for r in ok if not r["method"].startswith("gisif")]
    ours = next((r for r in ok if r["method"] == "gisif"), None)
    scipy_seconds = [r["seconds"] for r in ok if r["method"] == "scipy"]
    arpack_seconds = [r["seconds"] for r in ok if r["method"] == "gisif-arpack"]
    reference = None
    if ours:
        reference = np.load(f"/tmp/gisif-bench-gisif-{ours['mesh']}-{ours['k']}.npy")
    for r in ok:
        values = np.load(f"/tmp/gisif-bench-{r['method']}-{r['mesh']}-{r['k']}.npy")
        if reference is not None:
            r["max_eigenvalue_difference"] = float(np.abs(values - reference).max() / reference.max())
        if peers:
            r["speedup_vs_fastest_peer"] = min(peers) / r["seconds"]
        if scipy_seconds:
            r["speedup_vs_scipy"] = scipy_seconds[0] / r["seconds"]
        if arpack_seconds:
            r["speedup_vs_gisif_arpack"] = arpack_seconds[0] / r["seconds"]


def write_tables(rows: list[dict], out: Path, stem: str, exponents: dict[str, float]) -> None:
    out.mkdir(parents=True, exist_ok=True)
    columns = ["mesh", "vertices", "k", "method", "seconds", "peak_rss_mib", "max_relative_residual",
               "max_eigenvalue_difference", "speedup_vs_fastest_peer", "speedup_vs_scipy", "speedup_vs_gisif_arpack",
               "solver", "solve_seconds", "certify_seconds", "certify_fraction", "filled", "error", "loadavg"]
    with open(out / f"{stem}.csv", "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=columns)
        writer.writeheader()
        writer.writerows(rows)
    machine = {"cpus": os.cpu_count(), "threads": threads_report(), "date": time.strftime("%Y-%m-%d %H:%M"),
               "loadavg": load_average()}
    (out / f"{stem}.json").write_text(json.dumps({"machine": machine, "runs": rows,
                                                  "scaling_exponent": exponents}, indent=2) + "\n")
    print(f"\n{'mesh':>6} {'n':>8} {'k':>4} {'method':>12} {'seconds':>8} {'MiB':>7} {'residual':>9} "
          f"{'Δλ/λmax':>9} {'×fastest peer':>13} {'×scipy':>7} {'×arpack':>8} {'certify/solve':>13}")
    for r in rows:
        if "seconds" not in r:
            print(f"{r['mesh']:>6} {'':>8} {r['k']:>4} {r['method']:>12} error: {r['error']}")
            continue
        print(f"{r['mesh']:>6} {r['vertices']:>8} {r['k']:>4} {r['method']:>12} {r['seconds']:8.2f} "
              f"{r['peak_rss_mib']:7.0f} {r['max_relative_residual']:9.1e} "
              f"{r.get('max_eigenvalue_difference', float('nan')):9.1e} "
              f"{r.get('speedup_vs_fastest_peer', float('nan')):13.2f} "
              f"{r.get('speedup_vs_scipy', float('nan')):7.2f} {r.get('speedup_vs_gisif_arpack', float('nan')):8.2f} "
              f"{r.get('certify_fraction', float('nan')):13.3f}")
    for method, exponent in exponents.items():
        print(f"{method}: time ~ n^{exponent:.2f} over the subdivided sizes")
    print(f"wrote {out / f'{stem}.csv'} and {out / f'{stem}.json'}")


if __name__ == "__main__":
    main()
