"""``gisif analyze``, ``groups``, ``repair`` and ``demo``: the pipeline and its tables."""

from __future__ import annotations

from collections import Counter
from pathlib import Path
from typing import TYPE_CHECKING

from ...analysis.layout import result_files
from ...analysis.params import COMPONENT_POLICIES
from ...files import file_sha256, staged, to_json, write_json, write_text
from .arguments import (DEFAULT_OUT, add_analysis_options, add_output_options, add_shape_options, command,
                        output_formats, params_from, require_extra)
from .outputs import claim_outputs, finish, say, shape_name

if TYPE_CHECKING:
    from ...analysis.result import Analysis

#: Groups ``gisif analyze`` lists without ``--groups``.
SUMMARY_GROUPS = 8


def register(commands) -> None:
    p = command(commands, run_analyze)
    p.add_argument("shape", type=Path, help="mesh (.obj, .off, .ply, .stl) or point cloud (.xyz, .txt, .pts, "
                                            ".npy, .ply without faces)")
    add_analysis_options(p)
    p.add_argument("--as-points", action="store_true", help="treat a mesh file as the point cloud of its vertices")
    p.add_argument("--repair", action="store_true",
                   help="repair non-manifold edges and vertices, duplicate and degenerate faces, and "
                        "unreferenced vertices first (pymeshlab); the npz then maps vertices back")
    p.add_argument("--components", choices=COMPONENT_POLICIES, default="largest",
                   help="several connected components: analyze the largest (default, with a warning) "
                        "or each one (STEM.c0, STEM.c1, ...)")
    add_output_options(p, DEFAULT_OUT)
    _add_groups_option(p)

    p = command(commands, run_groups)
    add_shape_options(p)
    p.add_argument("--out", type=Path, default=None, help="also write the table to this JSON file")

    p = command(commands, run_repair, extra="perturb", threads=False)
    p.add_argument("shape", type=Path, help="mesh file (.obj, .off, .ply, .stl)")
    p.add_argument("--out", type=Path, required=True, help="repaired mesh (.off, .obj or .ply)")
    p.add_argument("--force", action="store_true", help="overwrite existing files")

    p = command(commands, run_demo)
    add_analysis_options(p)
    add_output_options(p, DEFAULT_OUT / "demo")
    _add_groups_option(p)


def _add_groups_option(parser) -> None:
    parser.add_argument("--groups", action="store_true",
                        help=f"print every group (range, eigenvalue, multiplicity, in the SFE) instead of a summary "
                             f"with the first {SUMMARY_GROUPS}; 'gisif groups' adds the evidence for each")


def claim_results(args, names: list[str]) -> None:
    """Claim the result files of the shapes ``names`` (``claim_outputs``), before the first is analyzed."""
    claim_outputs(args, result_files(args.out, names, output_formats(args)["formats"]))


def _analyze_and_write(shape, args, extra: dict | None = None, before: dict | None = None) -> dict:
    """Analyze and write one shape (its results claimed by ``claim_results``); its summary with the files
    written and the seconds of every stage (``before``: stages already timed, e.g. reading)."""
    from ...analysis.saved import summary
    from ..one_shape import write_results
    from .runner import analyze_with_options

    analysis = analyze_with_options(shape, args)
    paths, written = write_results(analysis, args.out, force=args.force, extra=extra, **output_formats(args))
    report = format_report(analysis) if args.groups else format_summary(analysis)
    say(args, report, *(f"wrote {path}" for path in paths.values()))
    stages = {**(before or {}), **analysis.timings, "write": written}
    return {**summary(analysis), **(extra or {}), "stage_seconds": stages, "outputs": paths}


def run_analyze(args) -> None:
    """Spectrum, groups, GISIFs and SFE of a shape.

    Compute the Laplace-Beltrami spectrum, group repeated eigenvalues, and write GISIFs and the symmetry-
    factored embedding as DIR/STEM.npz, DIR/STEM.ply (or .vtu) and DIR/STEM.json.
    """
    if args.repair:
        require_extra(args, "perturb", "analyze --repair")
    known = [shape_name(args)] if args.components == "largest" else []
    claim_results(args, known)
    from ..one_shape import read_prepared
    from .runner import print_notes

    ready = read_prepared(args.shape, params_from(args).k, args.as_points, args.repair, args.components)
    source = {"input": str(args.shape), "input_sha256": file_sha256(args.shape), "notes": ready.notes,
              "repair": ready.repair}
    claim_results(args, [shape.name for shape in ready.shapes if shape.name not in known])
    print_notes(ready.notes)
    summaries = [_analyze_and_write(shape, args, source, ready.seconds) for shape in ready.shapes]
    finish(args, [path for row in summaries for path in row["outputs"].values()], shapes=summaries)


def run_repair(args) -> None:
    """Repair a broken mesh and report what changed.

    Repair non-manifold edges and vertices, duplicate and degenerate faces, duplicate and unreferenced
    vertices with pymeshlab. Writes the mesh and FILE.repair.json with what changed and, for each output
    vertex, its id in the input (source_vertex_ids).
    """
    report_path = args.out.with_name(args.out.name + ".repair.json")
    claim_outputs(args, [args.out, report_path])
    from ...shapes.io import check_mesh_path, read_shape, write_mesh
    from ...shapes.repair import repair

    check_mesh_path(args.out)
    shape = read_shape(args.shape)
    fixed, report = repair(shape)
    with staged([args.out, report_path]) as (mesh_file, report_file):
        write_mesh(mesh_file, fixed, atomic=False)
        write_text(report_file, to_json({"input": str(args.shape), **report, "source_vertex_ids": fixed.source_ids}))
    remaining = ", ".join(f"{code} ({count})" for code, count in report["after"].items()) or "none"
    steps = [f"{step['what']}: {step['vertices']:+d} vertices, {step['faces']:+d} faces" for step in report["steps"]]
    say(args, *steps, f"remaining findings: {remaining}", f"wrote {args.out} and {report_path}")
    finish(args, [args.out, report_path], **report)


def run_demo(args) -> None:
    """Analyze the bundled synthetic star and sphere.

    Run analyze on the synthetic five-point star (symmetry group D5h) and the unit icosphere (10242 vertices),
    generated by gisif.synthetic.
    """
    from ...synthetic import sphere, star

    shapes = [symmetric.shape for symmetric in (star(), sphere(5))]
    claim_results(args, [shape.name for shape in shapes])
    summaries = []
    for shape in shapes:
        summaries.append(_analyze_and_write(shape, args))
        say(args, "")
    say(args, f"results are in {args.out.resolve()}")
    finish(args, [path for row in summaries for path in row["outputs"].values()], shapes=summaries)


def run_groups(args) -> None:
    """The group table with the evidence for each multiplicity.

    Decide which eigenvalues are repeated and print one row per group: eigenvalue, multiplicity, the gaps to
    its neighbours (Weyl units), the relative invariance error of its GISIF under the shape's self-map, the
    cancellation ratio of the merge that formed it, what decided and a confidence in [0, 1]. --out writes the
    table as JSON.
    """
    claim_outputs(args, [] if args.out is None else [args.out])
    from .runner import read_and_analyze

    analysis = read_and_analyze(args)
    say(args, format_groups(analysis))
    table = {"shape": str(args.shape), "eps": analysis.params.eps, "select": analysis.params.select,
             "groups": analysis.group_table()}
    if args.out is not None:
        write_json(args.out, table)
        say(args, f"wrote {args.out}")
    finish(args, [] if args.out is None else [args.out], **{key: table[key] for key in ("eps", "select", "groups")})


def _number(value, digits: int = 3) -> str:
    return "-" if value is None else f"{value:.{digits}g}"


def format_groups(analysis: Analysis) -> str:
    """The ``gisif groups`` table: one row per group with its evidence and confidence."""
    rows = analysis.group_table()
    lines = [f"{analysis.shape.name}: {len(rows)} groups of the first {analysis.spectrum.k} eigenvalues, "
             f"eps = {analysis.params.eps} (gaps in units of 4*pi/area)",
             f"{'group':>5} {'eigenvalue':>11} {'mult':>4} {'gap_before':>10} {'gap_after':>9} "
             f"{'invariance':>10} {'cancel':>7} {'conf':>5} {'sfe':>3} {'sfe_err':>7}  basis"]
    for row in rows:
        lines.append(f"{row['group']:>5} {row['eigenvalue']:>11.5g} {row['multiplicity']:>4} "
                     f"{_number(row.get('gap_before')):>10} {_number(row.get('gap_after')):>9} "
                     f"{_number(row.get('invariance')):>10} {_number(row.get('cancellation')):>7} "
                     f"{_number(row.get('confidence'), 2):>5} {'*' if row['in_sfe'] else '':>3} "
                     f"{_number(row.get('sfe_error')):>7}  {row.get('basis', 'fixed eps')}")
    lines += [f"groups {row['group']} and {row['group'] + 1}: {row['split_after']}" for row in rows[:-1]
              if row.get("split_after")]
    return "\n".join(lines)


def format_summary(analysis: Analysis) -> str:
    """What ``gisif analyze`` prints by default: the size, the groups by multiplicity, the first
    ``SUMMARY_GROUPS`` groups and the stage timings, in three lines.

    Examples
    --------
    >>> from gisif.analysis.pipeline import analyze
    >>> from gisif.synthetic import sphere
    >>> a = analyze(sphere(3).shape, k=25, eps=0.1, select="first", m=4)
    >>> for line in format_summary(a).splitlines()[:2]:
    ...     print(line)
    sphere: 642 vertices, k = 25, 5 groups (multiplicity 1 ×1, 3 ×1, 5 ×1, 7 ×1, 9 ×1), SFE of 4 GISIFs
    groups: [0,1) 0 ×1, [1,4) 2 ×3, [4,9) 5.97 ×5, [9,16) 11.8 ×7, [16,25) 19.5 ×9
    """
    from ...spectral.operators import default_operator

    shape, rows = analysis.shape, analysis.group_table()
    counts = ", ".join(f"{m} ×{c}" for m, c in sorted(Counter(analysis.multiplicities.tolist()).items()))
    top = max(abs(r["eigenvalue"]) for r in rows)
    shown = ", ".join(f"[{r['start']},{r['stop']}) {_rounded(r['eigenvalue'], top):.3g} ×{r['multiplicity']}"
                      for r in rows[:SUMMARY_GROUPS])
    left = len(rows) - SUMMARY_GROUPS
    more = f", ... ({left} more; --groups lists every group)" if left > 0 else ""
    times = ", ".join(f"{stage} {seconds:.2f} s" for stage, seconds in analysis.timings.items())
    size = f"{shape.n_vertices} {'points' if shape.is_point_cloud else 'vertices'}"
    if analysis.params.operator != default_operator(shape):
        size += f" ({analysis.params.operator} operator)"
    elif shape.is_point_cloud:
        size += f" ({analysis.params.operator} operator, the default for point clouds)"
    return "\n".join([f"{shape.name}: {size}, k = {analysis.spectrum.k}, {len(rows)} groups "
                      f"(multiplicity {counts}), SFE of {len(analysis.sfe_columns)} GISIFs",
                      f"groups: {shown}{more}", f"timings: {times}"])


def _rounded(value: float, top: float) -> float:
    """``value`` with rounding noise below 1e-8 of ``top`` shown as 0 (λ₀ is 0 up to the solver's accuracy)."""
    return 0.0 if abs(value) <= 1e-8 * top else value


def format_report(analysis: Analysis) -> str:
    """The group table and stage timings as printed by ``gisif analyze --groups``."""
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
