"""The ``gisif`` command."""

from __future__ import annotations

import argparse
import logging
import sys
import time
from pathlib import Path

import numpy as np

from . import __version__
from .cache import SpectrumCache, default_cache_dir
from .embedding import DEFAULT_M, SELECTIONS
from .errors import GisifError, ParameterError
from .groups import DEFAULT_EPS, parse_eps
from .operators import OPERATORS
from .io import read_shape, refuse_existing
from .pipeline import COMPONENT_POLICIES, DEFAULT_K, Analysis, analyze, prepare, write_analysis

DEFAULT_OUT = Path("gisif-out")
#: Spectral defaults of orbits, segment, mirror and evaluate: automatic multiplicities and GISIF selection,
#: which beat the paper's fixed choices on every shared FAUST/TOSCA shape (docs/experiments/multiplicity.md).
APPLICATION_DEFAULTS = {"eps_default": "auto", "select_default": "auto"}


def _eps_argument(text: str) -> float | str:
    try:
        return parse_eps(text)
    except ParameterError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _smoothing_argument(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not value >= 0 or value == float("inf"):
        raise argparse.ArgumentTypeError(f"must be a number >= 0 (a fraction of sqrt(area)), got {text!r}")
    return value


def _add_spectral_options(parser: argparse.ArgumentParser, eps_default: float | str = DEFAULT_EPS,
                          select_default: str = "first") -> None:
    parser.add_argument("--k", type=int, default=DEFAULT_K, help=f"number of eigenpairs (default {DEFAULT_K})")
    parser.add_argument("--eps", type=_eps_argument, default=eps_default,
                        help="grouping threshold for repeated eigenvalues, in units of the Weyl mean "
                             "spacing 4*pi/area, or 'auto' to decide multiplicities from the eigenfunctions "
                             f"(their invariance; see 'gisif groups') (default {eps_default})")
    parser.add_argument("--m", type=int, default=DEFAULT_M,
                        help=f"number of non-constant GISIFs in the symmetry-factored embedding (default {DEFAULT_M}; "
                             "with --select auto the number that defines the self-map and the least number used)")
    parser.add_argument("--select", choices=SELECTIONS, default=select_default,
                        help="GISIFs of the embedding: 'first' m non-constant ones (the paper) or "
                             "'auto': the informative ones (not nearly constant, not concentrated) whose "
                             f"invariance error under the shape's SFD self-map is below 0.5 (default {select_default})")
    parser.add_argument("--mass", choices=["voronoi", "barycentric"], default="voronoi",
                        help="lumped mass matrix (default voronoi)")
    parser.add_argument("--operator", choices=OPERATORS, default=None,
                        help="Laplace-Beltrami operator: cotangent (meshes, default), pbmh (point-based "
                             "manifold harmonics, default for point clouds) or tufted (robust Laplacian)")
    parser.add_argument("--no-cache", action="store_true",
                        help="do not reuse or store spectra in the cache ($GISIF_CACHE_DIR, default "
                             "~/.cache/gisif/spectra)")


def _add_output_options(parser: argparse.ArgumentParser, default_out: Path) -> None:
    parser.add_argument("--out", type=Path, default=default_out, help=f"output folder (default ./{default_out})")
    parser.add_argument("--force", action="store_true", help="overwrite existing results")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``gisif`` command."""
    parser = argparse.ArgumentParser(prog="gisif", description="Spectral Global Intrinsic Symmetry Invariant "
                                     "Functions (GISIFs) of 3D shapes.")
    parser.add_argument("--version", action="version", version=f"gisif {__version__}")
    parser.add_argument("--debug", action="store_true", help="show tracebacks for errors")
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = commands.add_parser("analyze", help="spectrum, groups, GISIFs and SFE of a shape",
                            description="Compute the Laplace-Beltrami spectrum, group repeated eigenvalues, "
                                        "and write GISIFs and the symmetry-factored embedding as "
                                        "DIR/STEM.npz, DIR/STEM.ply and DIR/STEM.json.")
    p.add_argument("shape", type=Path, help="mesh (.obj, .off, .ply, .stl) or point cloud (.xyz, .txt, .pts, "
                                            ".npy, .ply without faces)")
    _add_spectral_options(p)
    p.add_argument("--as-points", action="store_true", help="treat a mesh file as the point cloud of its vertices")
    p.add_argument("--repair", action="store_true",
                   help="repair non-manifold edges and vertices, duplicate and degenerate faces, and "
                        "unreferenced vertices first (pymeshlab); the npz then maps vertices back")
    p.add_argument("--components", choices=COMPONENT_POLICIES, default="largest",
                   help="several connected components: analyze the largest (default, with a warning) "
                        "or each one (STEM.c0, STEM.c1, ...)")
    _add_output_options(p, DEFAULT_OUT)
    p.set_defaults(run=_run_analyze)

    p = commands.add_parser("groups", help="the group table with the evidence for each multiplicity",
                            description="Decide which eigenvalues are repeated and print one row per group: "
                                        "eigenvalue, multiplicity, the gaps to its neighbours (Weyl units), the "
                                        "relative invariance error of its GISIF under the shape's self-map, the "
                                        "cancellation ratio of the merge that formed it, what decided and a "
                                        "confidence in [0, 1]. --eps defaults to auto here. --json writes the "
                                        "table as JSON.")
    _add_shape_options(p, eps_default="auto")
    p.add_argument("--json", type=Path, default=None, help="also write the table to this JSON file")
    p.set_defaults(run=_run_groups)

    p = commands.add_parser("repair", help="repair a broken mesh and report what changed",
                            description="Repair non-manifold edges and vertices, duplicate and degenerate "
                                        "faces, duplicate and unreferenced vertices with pymeshlab. Writes "
                                        "the mesh and FILE.repair.json with what changed and, for each output "
                                        "vertex, its id in the input (source_vertex_ids).")
    p.add_argument("shape", type=Path, help="mesh file (.obj, .off, .ply, .stl)")
    p.add_argument("--out", type=Path, required=True, help="repaired mesh (.off, .obj or .ply)")
    p.add_argument("--force", action="store_true", help="overwrite existing files")
    p.set_defaults(run=_run_repair)

    p = commands.add_parser("demo", help="analyze the bundled synthetic star and sphere",
                            description="Run analyze on the synthetic five-point star (symmetry group D5h) "
                                        "and the unit icosphere (10242 vertices), generated by gisif.synthetic.")
    _add_spectral_options(p)
    _add_output_options(p, DEFAULT_OUT / "demo")
    p.set_defaults(run=_run_demo)

    p = commands.add_parser("batch", help="analyze many shapes on local processes or a Dask cluster",
                            description="Run analyze on every shape in INPUTS (files, folders, globs) into "
                                        "DIR, skipping shapes whose results exist with the same parameters. "
                                        "Writes DIR/summary.csv and DIR/summary.json. Exit status 0 when "
                                        "every shape succeeded, 1 otherwise. Shapes of several components "
                                        "are analyzed on their largest one.")
    p.add_argument("inputs", nargs="+", help="shape files, folders (searched recursively) or glob patterns")
    _add_spectral_options(p)
    p.add_argument("--out", type=Path, required=True, help="output folder")
    p.add_argument("--jobs", type=int, default=None, help="local worker processes (default: one per core)")
    p.add_argument("--scheduler", default=None, help="address of an existing Dask scheduler, tcp://host:port")
    p.add_argument("--dask-workers", type=int, default=None, help="start a local Dask cluster with N workers")
    p.add_argument("--threads", type=int, default=1, help="BLAS threads per worker (default 1)")
    p.add_argument("--evaluate", action="store_true",
                   help="score GISIF invariance against ground truth found beside each shape "
                        "(NAME.vts + NAME.sym.vts, or FILE.symmetry.npz)")
    p.add_argument("--force", action="store_true", help="redo shapes whose results exist")
    p.set_defaults(run=_run_batch)

    p = commands.add_parser("orbits", help="symmetry orbits of source vertices (automatic threshold)",
                            description="The symmetry orbit of each source: the local minima of SFD(source, .) "
                                        "below a threshold chosen per source at the largest gap of the minima. "
                                        "Writes JSON with the orbit ids, their SFD, the threshold and a "
                                        "confidence per orbit point.")
    _add_shape_options(p, **APPLICATION_DEFAULTS)
    p.add_argument("--source", type=int, action="append", required=True, help="source vertex id (repeatable)")
    p.add_argument("--out", type=Path, default=None, help="JSON file (default gisif-out/STEM.orbits.json)")
    p.set_defaults(run=_run_orbits)

    p = commands.add_parser("segment", help="symmetry-aware segmentation (k-means on the SFE)",
                            description="k-means on the symmetry-factored embedding (seeded, several restarts), "
                                        "after a short heat diffusion of the embedding (--smoothing); "
                                        "writes DIR/STEM.segments.ply (property 'label') and .npz ('labels').")
    _add_shape_options(p, **APPLICATION_DEFAULTS)
    p.add_argument("--clusters", type=int, required=True, help="number of segments K")
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    _add_smoothing_option(p)
    p.add_argument("--out", type=Path, default=DEFAULT_OUT, help=f"output folder (default ./{DEFAULT_OUT})")
    p.set_defaults(run=_run_segment)

    p = commands.add_parser("mirror", help="mirror map of a shape with a dominant reflection",
                            description="For every vertex its symmetric partner: the best SFD match outside its "
                                        "neighbourhood ('raw'), refined by a functional map iteration restricted "
                                        "to involutions ('refined'). Writes an npz with both (0-based ids).")
    _add_shape_options(p, **APPLICATION_DEFAULTS)
    p.add_argument("--out", type=Path, required=True, help="output .npz")
    _add_refine_option(p)
    p.set_defaults(run=_run_mirror)

    p = commands.add_parser("symmetries", help="every intrinsic symmetry as a map, and the group they form",
                            description="Every intrinsic symmetry found: a vertex map and a functional map "
                                        "(block diagonal on the eigenspaces) per element, its order, whether it "
                                        "reverses orientation, its fixed points and a confidence; the group's "
                                        "multiplication table and its point-group name. Writes an npz.")
    _add_shape_options(p, **APPLICATION_DEFAULTS)
    p.add_argument("--max-order", type=int, default=None, help="stop after this many elements (default 120)")
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    p.add_argument("--out", type=Path, required=True, help="output .npz")
    p.set_defaults(run=_run_symmetries)

    p = commands.add_parser("evaluate", help="scores against ground-truth symmetries",
                            description="Invariance of every GISIF, orbit precision/recall over random sources, "
                                        "segmentation symmetry (K = 6), and with --pairs the mirror hit rate "
                                        "(raw and refined) and the mirror maps' isometric distortion (raw, "
                                        "refined and the pairs' own map); with --symmetry also the symmetries "
                                        "found by 'gisif symmetries' against the true group. Prints JSON and "
                                        "writes it with --out.")
    _add_shape_options(p, **APPLICATION_DEFAULTS)
    truth = p.add_mutually_exclusive_group(required=True)
    truth.add_argument("--pairs", type=Path, nargs=2, metavar=("A.vts", "B.vts"),
                       help="symmetric pairs: line i of A and of B (1-based ids)")
    truth.add_argument("--symmetry", type=Path, help="FILE.symmetry.npz from gisif synth")
    p.add_argument("--sources", type=int, default=50, help="random sources for the orbit scores (default 50)")
    _add_refine_option(p)
    _add_smoothing_option(p)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", type=Path, default=None, help="JSON file")
    p.set_defaults(run=_run_evaluate)

    p = commands.add_parser("render", help="headless picture of fields (polyscope EGL)",
                            description="Render one or more fields of a shape headlessly (polyscope's EGL "
                                        "backend) to a PNG. FIELD names: gisif:G, sfe:J, hks:T, wks:E "
                                        "(T, E in 0..99), labels:K, sfd (with --source), x, y, z.")
    _add_shape_options(p)
    p.add_argument("--field", action="append", required=True, help="field to draw (repeatable)")
    p.add_argument("--source", type=int, default=None, help="source vertex: SFD field and orbit marks")
    p.add_argument("--view", choices=["front", "back", "side", "top", "iso"], default="front")
    p.add_argument("--cmap", default="jet", help="matplotlib colour map (default jet: blue-green-red)")
    p.add_argument("--colorbar", action="store_true", help="add a colour bar per panel")
    p.add_argument("--grid", action="store_true",
                   help="put all --field panels side by side in one figure (implied by several --field)")
    p.add_argument("--width", type=int, default=800)
    p.add_argument("--height", type=int, default=800)
    p.add_argument("--out", type=Path, required=True, help="PNG file")
    p.set_defaults(run=_run_render)

    p = commands.add_parser("view", help="interactive viewer (polyscope window)",
                            description="Open SHAPE in polyscope with every GISIF, SFE component, HKS/WKS "
                                        "(sliders), segmentation labels; click a vertex for SFD and its orbit "
                                        "(shift-click adds sources); regroup with another eps/m without a new "
                                        "solve. RESULTS.npz (from analyze) is reused when given.")
    _add_shape_options(p)
    p.add_argument("results", type=Path, nargs="?", default=None, help="STEM.npz written by gisif analyze")
    p.set_defaults(run=_run_view)

    p = commands.add_parser("perturb", help="noise, remeshing, decimation, point sampling or gluing of a mesh",
                            description="Write a perturbed copy of a mesh and FILE.map.npz with 'back': for each "
                                        "new vertex the id of its original vertex (identity for noise, nearest "
                                        "original vertex otherwise). Seeded.")
    p.add_argument("shape", type=Path, help="mesh file")
    how = p.add_mutually_exclusive_group(required=True)
    how.add_argument("--noise", type=float, help="Gaussian noise, std as a fraction of the mean edge length")
    how.add_argument("--remesh", action="store_true", help="isotropic remeshing at the mean edge length")
    how.add_argument("--decimate", type=float, metavar="F", help="quadric decimation to fraction F of the faces")
    how.add_argument("--points", type=int, metavar="N", help="sample N points uniformly by area (a cloud, .ply)")
    how.add_argument("--glue", action="store_true",
                     help="topological noise: bring the closest geodesically distant parts into contact and "
                          "fuse them (alpha wrap)")
    how.add_argument("--bridge", action="store_true",
                     help="topological noise without moving the surface: join the closest geodesically distant "
                          "parts by a thin tube (genus + 1)")
    p.add_argument("--direction", choices=["normal", "isotropic"], default="normal",
                   help="noise along the normals (default) or in 3-D")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", type=Path, required=True, help="output mesh (.off, .obj, .ply)")
    p.add_argument("--force", action="store_true", help="overwrite existing files")
    p.set_defaults(run=_run_perturb)

    from .synthetic import SHAPES

    p = commands.add_parser("synth", help="write a synthetic shape with its exact symmetry group",
                            description="Write a synthetic shape and the sidecar FILE.symmetry.npz with its "
                                        "symmetry group: perms (|G|, n) vertex permutations, matrices "
                                        "(|G|, 3, 3) and names of the elements.")
    p.add_argument("name", choices=sorted(SHAPES), help="which shape")
    p.add_argument("--resolution", type=int, default=None,
                   help="tessellation resolution (each shape's default when omitted)")
    p.add_argument("--remeshed", action="store_true",
                   help="isotropic remeshing (pymeshlab): same surface, non-symmetric tessellation; "
                        "the sidecar then holds nearest-vertex maps")
    p.add_argument("--points", action="store_true", help="write the vertices as a point cloud (.ply)")
    p.add_argument("--out", type=Path, required=True, help="output mesh file (.off, .obj or .ply)")
    p.add_argument("--force", action="store_true", help="overwrite existing files")
    p.set_defaults(run=_run_synth)
    return parser


#: Meshes at least this large print each stage as it starts.
PROGRESS_VERTICES = 20_000


def _stage_printer(shape):
    if shape.n_vertices < PROGRESS_VERTICES:
        return None
    start = time.perf_counter()
    return lambda stage: print(f"[{time.perf_counter() - start:7.1f} s] {shape.name}: {stage} ...",
                               file=sys.stderr, flush=True)


def _cache(args) -> SpectrumCache | None:
    """The on-disk spectrum cache, or None with ``--no-cache``."""
    return None if args.no_cache else SpectrumCache(default_cache_dir())


def _refine_k(args) -> int:
    from .mirror import REFINE_START

    if args.refine_k < REFINE_START:
        raise ParameterError(f"--refine-k must be >= {REFINE_START} (the refinement starts from "
                             f"{REFINE_START} eigenfunctions), got {args.refine_k}")
    return args.refine_k


def _analyze(shape, args) -> Analysis:
    """``analyze`` with the command's options, the spectrum cache, progress and warnings on stderr."""
    analysis = analyze(shape, k=args.k, eps=args.eps, m=args.m, mass=args.mass, operator=args.operator,
                       cache=_cache(args), progress=_stage_printer(shape), select=args.select)
    for warning in analysis.params["warnings"]:
        print(f"warning: {warning}", file=sys.stderr)
    return analysis


def _analyze_and_write(shape, args, extra: dict | None = None) -> None:
    analysis = _analyze(shape, args)
    paths = write_analysis(analysis, args.out, force=args.force, extra=extra)
    print(format_report(analysis))
    for path in paths.values():
        print(f"wrote {path}")


def _run_analyze(args) -> None:
    shapes, notes, report = prepare(read_shape(args.shape, as_points=args.as_points), args.k, args.repair,
                                    args.components)
    for note in notes:
        print(f"note: {note}", file=sys.stderr)
    for shape in shapes:
        _analyze_and_write(shape, args, {"input": str(args.shape), "notes": notes, "repair": report})


def _run_repair(args) -> None:
    from .io import write_json, write_mesh
    from .repair import repair

    shape = read_shape(args.shape)
    report_path = args.out.with_name(args.out.name + ".repair.json")
    refuse_existing([args.out, report_path], args.force)
    fixed, report = repair(shape)
    write_mesh(args.out, fixed)
    write_json(report_path, {"input": str(args.shape), **report, "source_vertex_ids": fixed.source_ids})
    for step in report["steps"]:
        print(f"{step['what']}: {step['vertices']:+d} vertices, {step['faces']:+d} faces")
    remaining = ", ".join(f"{code} ({count})" for code, count in report["after"].items()) or "none"
    print(f"remaining findings: {remaining}")
    print(f"wrote {args.out} and {report_path}")


def _run_demo(args) -> None:
    from .synthetic import sphere, star

    for symmetric in (star(), sphere(5)):
        _analyze_and_write(symmetric.shape, args)
        print()
    print(f"results are in {args.out.resolve()}")


def _add_refine_option(p) -> None:
    from .mirror import REFINE_K

    p.add_argument("--refine-k", type=int, default=REFINE_K,
                   help=f"eigenpairs the mirror-map refinement grows to (default {REFINE_K}; more than --k "
                        "costs one more solve, cached)")


def _add_smoothing_option(p) -> None:
    from .segmentation import SMOOTHING

    p.add_argument("--smoothing", type=_smoothing_argument, default=SMOOTHING,
                   help=f"diffusion length of the SFE before k-means, as a fraction of sqrt(area) (default "
                        f"{SMOOTHING}; 0: k-means on the plain SFE, as in the paper)")


def _add_shape_options(p, eps_default: float | str = DEFAULT_EPS, select_default: str = "first") -> None:
    p.add_argument("shape", type=Path, help="mesh or point cloud file")
    _add_spectral_options(p, eps_default, select_default)
    p.add_argument("--as-points", action="store_true", help="treat a mesh file as the point cloud of its vertices")
    p.add_argument("--force", action="store_true", help="overwrite existing output")


def _analysis(args):
    shape = read_shape(args.shape, as_points=args.as_points)
    shapes, notes, _ = prepare(shape, args.k, components="largest")
    for note in notes:
        print(f"note: {note}", file=sys.stderr)
    return _analyze(shapes[0], args)


def _run_orbits(args) -> None:
    from .io import write_json
    from .orbits import neighbourhood_graph, symmetry_orbit

    analysis = _analysis(args)
    out = args.out or DEFAULT_OUT / f"{analysis.shape.name}.orbits.json"
    refuse_existing([out], args.force)
    graph = neighbourhood_graph(analysis.shape)
    n = analysis.shape.n_vertices
    bad = [s for s in args.source if not 0 <= s < n]
    if bad:
        raise ParameterError(f"source ids {bad} are outside 0..{n - 1}")
    orbits = [symmetry_orbit(analysis.sfe, graph, s) for s in args.source]
    for orbit in orbits:
        print(f"source {orbit.source}: {len(orbit.ids)} points, threshold {orbit.threshold:.3g}: "
              f"{' '.join(map(str, orbit.ids.tolist()))}")
    write_json(out, {"shape": str(args.shape), "parameters": analysis.params,
                     "orbits": [o.as_dict() for o in orbits]})
    print(f"wrote {out}")


def _run_segment(args) -> None:
    from .io import atomic_paths, write_npz, write_ply
    from .segmentation import segment_analysis

    analysis = _analysis(args)
    labels = segment_analysis(analysis, args.clusters, args.seed, args.smoothing)
    paths = [args.out / f"{analysis.shape.name}.segments.{ext}" for ext in ("ply", "npz")]
    refuse_existing(paths, args.force)
    with atomic_paths(paths) as (ply, npz):
        write_ply(ply, analysis.shape, {"label": labels.astype(float)}, atomic=False)
        write_npz(npz, {"labels": labels, "clusters": args.clusters, "seed": args.seed, "smoothing": args.smoothing})
    sizes = ", ".join(str(c) for c in np.bincount(labels))
    print(f"{args.clusters} segments of sizes {sizes}; wrote {paths[0]} and {paths[1]}")


def _run_mirror(args) -> None:
    from .io import atomic_path
    from .mirror import mirror_maps

    analysis = _analysis(args)
    refuse_existing([args.out], args.force)
    raw, refined = mirror_maps(analysis, _refine_k(args), _cache(args), _stage_printer(analysis.shape))
    with atomic_path(args.out) as tmp, open(tmp, "wb") as fh:
        np.savez(fh, raw=raw, refined=refined)
    involution = float(np.mean(refined[refined] == np.arange(len(refined))))
    print(f"mirror map of {len(raw)} vertices ({involution:.1%} of the refined map is an involution); "
          f"wrote {args.out}")


def _run_symmetries(args) -> None:
    from .io import atomic_path
    from .symmetry_group import MAX_ORDER, symmetries

    analysis = _analysis(args)
    refuse_existing([args.out], args.force)
    found = symmetries(analysis, max_order=args.max_order or MAX_ORDER, seed=args.seed,
                       progress=_stage_printer(analysis.shape))
    with atomic_path(args.out) as tmp, open(tmp, "wb") as fh:
        np.savez(fh, **found.as_arrays())
    print(f"{found.order} symmetries, group {found.name} (closure error {found.closure_error:.3g})")
    for e in range(found.order):
        print(f"  {e:3d}: order {found.orders[e]}, {'reverses' if found.reverses[e] else 'keeps'} orientation, "
              f"{found.fixed_points[e]} fixed vertices, confidence {found.confidence[e]:.3f}")
    print(f"wrote {args.out}")


def _run_evaluate(args) -> None:
    from .evaluate import evaluate, pair_maps
    from .io import read_symmetry, read_vts, to_json, write_json

    analysis = _analysis(args)
    n = analysis.shape.n_vertices
    pairs = None
    if args.pairs:
        pairs = (read_vts(args.pairs[0]), read_vts(args.pairs[1]))
        if max(pairs[0].max(), pairs[1].max()) >= n or len(pairs[0]) != len(pairs[1]):
            raise ParameterError(f"{args.pairs[0]} and {args.pairs[1]} must list the same number of ids, "
                                 f"all below {n + 1} (1-based)")
        maps = pair_maps(*pairs, n)
    else:
        maps = read_symmetry(args.symmetry)["perms"]
        if maps.shape[1] != n:
            raise ParameterError(f"{args.symmetry} has maps of {maps.shape[1]} vertices, the shape has {n}")
    if args.out:
        refuse_existing([args.out], args.force)
    scores = evaluate(analysis, maps, pairs, sources=args.sources, seed=args.seed, refine_k=_refine_k(args),
                      cache=_cache(args), smoothing=args.smoothing)
    if args.symmetry:
        from .evaluate import symmetry_scores
        from .symmetry_group import symmetries

        scores["symmetries"] = symmetry_scores(symmetries(analysis, seed=args.seed), maps, analysis.shape.V,
                                               analysis.spectrum.area)
    print(to_json(scores), end="")
    if args.out:
        write_json(args.out, scores)


def _run_render(args) -> None:
    from .fields import field
    from .orbits import neighbourhood_graph, symmetry_orbit
    from .viewer import render

    analysis = _analysis(args)
    refuse_existing([args.out], args.force)
    fields = [field(analysis, name, args.source) for name in args.field]
    marks = None
    if args.source is not None:
        marks = symmetry_orbit(analysis.sfe, neighbourhood_graph(analysis.shape), args.source).ids
    render(analysis.shape, fields, args.out, args.view, (args.width, args.height), args.cmap, args.colorbar, marks)
    print(f"wrote {args.out}")


def _run_view(args) -> None:
    from .pipeline import read_analysis
    from .viewer import view

    if args.results is not None:
        view(read_analysis(read_shape(args.shape, as_points=args.as_points), args.results))
    else:
        view(_analysis(args))


def _run_perturb(args) -> None:
    from . import perturb
    from .io import atomic_path, write_mesh

    shape = read_shape(args.shape)
    if shape.is_point_cloud:
        raise ParameterError(f"{args.shape}: perturb needs a mesh")
    if args.noise is not None:
        new, back = perturb.gaussian_noise(shape, args.noise, args.seed, args.direction)
    elif args.remesh:
        new, back = perturb.remesh(shape)
    elif args.decimate is not None:
        new, back = perturb.decimate(shape, args.decimate)
    elif args.glue:
        new, back = perturb.glue(shape, seed=args.seed)
    elif args.bridge:
        new, back = perturb.bridge(shape, seed=args.seed)
    else:
        new, back = perturb.sample_points(shape, args.points, args.seed)
    map_path = args.out.with_name(args.out.name + ".map.npz")
    refuse_existing([args.out, map_path], args.force)
    write_mesh(args.out, new)
    with atomic_path(map_path) as tmp, open(tmp, "wb") as fh:
        np.savez(fh, back=back)
    print(f"wrote {args.out} ({new.n_vertices} vertices) and {map_path}")


def _run_batch(args) -> int:
    from tqdm import tqdm

    from .batch import BatchParams, run

    params = BatchParams(k=args.k, eps=args.eps, m=args.m, select=args.select, mass=args.mass, operator=args.operator,
                         evaluate=args.evaluate, threads=args.threads)
    bar = tqdm(unit="shape", desc="gisif batch", file=sys.stderr, disable=None)
    failures = 0

    def progress(row: dict) -> None:
        nonlocal failures
        failures += row["status"] == "failed"
        bar.update(1)
        bar.set_postfix(failed=failures)
        if row["status"] == "failed":
            bar.write(f"failed: {row['shape']}: {row['error']}", file=sys.stderr)

    rows = run(args.inputs, args.out, params, jobs=args.jobs, scheduler=args.scheduler,
               dask_workers=args.dask_workers, force=args.force, progress=progress)
    bar.close()
    counts = {status: sum(r["status"] == status for r in rows) for status in ("done", "skipped", "failed")}
    print(f"{len(rows)} shapes: {counts['done']} done, {counts['skipped']} skipped, {counts['failed']} failed")
    print(f"wrote {args.out / 'summary.csv'} and {args.out / 'summary.json'}")
    return 1 if counts["failed"] else 0


def _run_synth(args) -> None:
    from .synthetic import SHAPES, as_point_cloud, remeshed, write_symmetric_shape

    make = SHAPES[args.name]
    symmetric = make() if args.resolution is None else make(resolution=args.resolution)
    if args.remeshed:
        symmetric = remeshed(symmetric)
    if args.points:
        symmetric = as_point_cloud(symmetric)
    sidecar = args.out.with_name(args.out.name + ".symmetry.npz")
    refuse_existing([args.out, sidecar], args.force)
    write_symmetric_shape(args.out, symmetric)
    kind = "exact" if symmetric.exact else "nearest-vertex"
    print(f"wrote {args.out} ({symmetric.shape.n_vertices} vertices) and {sidecar} "
          f"({symmetric.order} {kind} symmetries)")


def _run_groups(args) -> None:
    from .io import write_json

    if args.json is not None:
        refuse_existing([args.json], args.force)
    analysis = _analysis(args)
    print(format_groups(analysis))
    if args.json is not None:
        write_json(args.json, {"shape": analysis.shape.name, "eps": analysis.params["eps"],
                               "select": analysis.params["select"], "groups": analysis.group_table()})
        print(f"wrote {args.json}")


def _number(value, digits: int = 3) -> str:
    return "-" if value is None else f"{value:.{digits}g}"


def format_groups(analysis: Analysis) -> str:
    """The ``gisif groups`` table: one row per group with its evidence and confidence."""
    rows = analysis.group_table()
    lines = [f"{analysis.shape.name}: {len(rows)} groups of the first {analysis.spectrum.k} eigenvalues, "
             f"eps = {analysis.params['eps']} (gaps in units of 4*pi/area)",
             f"{'group':>5} {'eigenvalue':>11} {'mult':>4} {'gap_before':>10} {'gap_after':>9} "
             f"{'invariance':>10} {'cancel':>7} {'conf':>5} {'sfe':>3} {'sfe_err':>7}  basis"]
    for row in rows:
        lines.append(f"{row['group']:>5} {row['eigenvalue']:>11.5g} {row['multiplicity']:>4} "
                     f"{_number(row.get('gap_before')):>10} {_number(row.get('gap_after')):>9} "
                     f"{_number(row.get('invariance')):>10} {_number(row.get('cancellation')):>7} "
                     f"{_number(row.get('confidence'), 2):>5} {'*' if row['in_sfe'] else '':>3} "
                     f"{_number(row.get('sfe_error')):>7}  {row.get('basis', 'fixed eps')}")
    return "\n".join(lines)


def format_report(analysis: Analysis) -> str:
    """The group table and stage timings as printed by ``gisif analyze``."""
    shape = analysis.shape
    lines = [f"{shape.name}: {shape.n_vertices} vertices, k = {analysis.spectrum.k}, "
             f"{len(analysis.groups)} groups, SFE of {len(analysis.sfe_columns)} GISIFs",
             f"{'group':>5}  {'range':>10}  {'eigenvalue':>12}  {'mult':>4}  sfe"]
    for row in analysis.group_table():
        span = f"[{row['start']}, {row['stop']})"
        lines.append(f"{row['group']:>5}  {span:>10}  {row['eigenvalue']:>12.6g}  {row['multiplicity']:>4}  "
                     f"{'*' if row['in_sfe'] else ''}")
    times = ", ".join(f"{stage} {seconds:.2f} s" for stage, seconds in analysis.timings.items())
    lines.append(f"timings: {times}")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit status (2 for bad input)."""
    args = build_parser().parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    try:
        status = args.run(args)
    except GisifError as exc:
        if args.debug:
            raise
        for line in str(exc).splitlines():
            print(f"gisif: error: {line}", file=sys.stderr)
        return 2
    return status or 0


if __name__ == "__main__":
    sys.exit(main())
