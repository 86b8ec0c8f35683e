"""``gisif orbits``, ``segment``, ``mirror`` and ``evaluate``: the symmetry applications and their scores."""

from __future__ import annotations

from pathlib import Path

from ...errors import ParameterError
from ...files import staged, write_json
from .arguments import (DEFAULT_OUT, add_refine_option, add_shape_options, add_smoothing_option, command, folder,
                        integer, symmetry_params)
from .messages import for_cli
from .outputs import claim_outputs, finish, say, shape_name


def register(commands) -> None:
    p = command(commands, run_orbits)
    add_shape_options(p)
    p.add_argument("--source", type=integer(0), action="append", required=True, help="source vertex id (repeatable)")
    p.add_argument("--out", type=Path, default=None, help="JSON file (default gisif-out/STEM.orbits.json)")
    p.add_argument("--no-mirror", action="store_true",
                   help="SFD minima only (the paper's rule); by default a source without an exact symmetry's gap "
                        "gets its image under the refined mirror map when that map is accepted as a mirror")
    add_refine_option(p)

    p = command(commands, run_segment)
    add_shape_options(p)
    p.add_argument("--clusters", type=integer(1), required=True, help="number of segments K")
    p.add_argument("--seed", type=integer(0), default=0, help="random seed of the k-means restarts (default 0)")
    add_smoothing_option(p)
    p.add_argument("--out", type=folder, default=DEFAULT_OUT,
                   help=f"output folder for STEM.segments.ply and .npz (default ./{DEFAULT_OUT})")

    p = command(commands, run_mirror)
    add_shape_options(p)
    p.add_argument("--out", type=Path, required=True, help="output .npz file (arrays 'raw' and 'refined')")
    add_refine_option(p)

    p = command(commands, run_symmetries)
    add_shape_options(p)
    p.add_argument("--max-order", type=integer(1), default=None,
                   help="stop after this many elements (default 120)")
    p.add_argument("--seed", type=integer(0), default=0, help="random seed of the anchors and probes (default 0)")
    p.add_argument("--out", type=Path, required=True, help="output .npz")
    add_refine_option(p)

    p = command(commands, run_evaluate)
    add_shape_options(p)
    truth = p.add_mutually_exclusive_group(required=True)
    truth.add_argument("--pairs", type=Path, nargs=2, metavar=("A.vts", "B.vts"),
                       help="symmetric pairs: line i of A and of B (1-based ids)")
    truth.add_argument("--symmetry", type=Path, help="FILE.symmetry.npz from gisif synth")
    p.add_argument("--random-sources", "--sources", dest="sources", type=integer(1), default=50,
                   help="how many random source vertices the orbit scores use (default 50; not vertex ids, unlike "
                        "orbits --source)")
    add_refine_option(p)
    add_smoothing_option(p)
    p.add_argument("--seed", type=integer(0), default=0, help="random seed of the sources and the k-means (default 0)")
    p.add_argument("--out", type=Path, default=None, help="also write the scores to this JSON file")


def check_sources(sources: list[int], n: int) -> None:
    """Raise ``ParameterError`` for source ids outside the shape."""
    bad = [s for s in sources if not 0 <= s < n]
    if bad:
        raise ParameterError(f"source ids {bad} are outside 0..{n - 1}")


def run_orbits(args) -> None:
    """Symmetry orbits of source vertices (automatic threshold, verified by the mirror map).

    The symmetry orbit of each source: where the SFD minima other than the source show an exact symmetry's
    gap, the local minima of SFD(source, .) below the threshold at that gap (minima within 0.1*sqrt(area) of
    the source are its own basin); otherwise (a near symmetry) the source and its image under the refined
    mirror map, when that map is accepted as a mirror (as gisif mirror reports; --no-mirror: the largest gap
    among the first minima). Writes JSON with the orbit ids, their SFD, the threshold, a confidence per orbit
    point and which rule made it ('by': sfd or maps).
    """
    params = symmetry_params(args)
    out = claim_outputs(args, [args.out or DEFAULT_OUT / f"{shape_name(args)}.orbits.json"])[0]
    from ...symmetry.mirror import accepted_mirror
    from .runner import read_and_analyze, spectrum_cache, stages, symmetry_context

    analysis = read_and_analyze(args, lambda shape: check_sources(args.source, shape.n_vertices),
                                refine=not args.no_mirror)
    params = symmetry_params(args, analysis.shape.n_vertices)
    maps = None
    if not args.no_mirror:
        with stages(args, f"gisif orbits {analysis.shape.name}") as progress:
            found = analysis.mirror_maps(params, spectrum_cache(args), symmetry_context(args, progress))
        maps = accepted_mirror(found)
    orbits = [analysis.orbit(s, maps, mirror=False) for s in args.source]
    result = {"shape": str(args.shape), "parameters": analysis.record(), "mirror_verified": maps is not None,
              "orbits": [o.as_dict() for o in orbits]}
    write_json(out, result)
    say(args, *(f"source {orbit.source}: {len(orbit.ids)} points ({orbit.by}), threshold {orbit.threshold:.3g}: "
                f"{' '.join(map(str, orbit.ids.tolist()))}" for orbit in orbits))
    say(args, f"wrote {out}")
    finish(args, [out], **{key: value for key, value in result.items() if key != "shape"})


def run_segment(args) -> None:
    """Symmetry-aware segmentation (k-means on the SFE).

    k-means on the symmetry-factored embedding (seeded, several restarts), after a short heat diffusion of the
    embedding (--smoothing); writes DIR/STEM.segments.ply (property 'label') and .npz ('labels').
    """
    paths = claim_outputs(args, [args.out / f"{shape_name(args)}.segments.{ext}" for ext in ("ply", "npz")])
    import numpy as np

    from ...analysis.field_files import write_fields_ply
    from ...npz import write_npz
    from .runner import read_and_analyze

    analysis = read_and_analyze(args)
    labels = analysis.segment(args.clusters, args.seed, args.smoothing)
    with staged(paths) as (ply, npz):
        write_fields_ply(ply, analysis.shape, {"label": labels.astype(float)}, quality=labels, atomic=False)
        write_npz(npz, {"labels": labels, "clusters": args.clusters, "seed": args.seed, "smoothing": args.smoothing},
                  atomic=False)
    sizes = np.bincount(labels, minlength=args.clusters)
    say(args, f"{args.clusters} segments of sizes {', '.join(map(str, sizes))}; wrote {paths[0]} and {paths[1]}")
    finish(args, paths, clusters=args.clusters, seed=args.seed, sizes=sizes)


def run_mirror(args) -> None:
    """Mirror map of a shape with a dominant reflection.

    For every vertex its symmetric partner: the best SFD match outside its neighbourhood ('raw'), and the
    refined map ('refined'): the raw map and the most plausible sign patterns of the low eigenfunctions are
    refined by functional maps restricted to involutions, the least distorting orientation-reversing one is kept
    and refined to --refine-k eigenpairs. Writes an npz with both (0-based ids) and per map its fixed-point
    fraction, orientation (+1 keeps, -1 reverses), geodesic distortion, confidence, involution share (vertices
    the map applied twice sends back), tear (edges it stretches), eigenspace residual, the acceptance classifier's
    probability and whether it is accepted as a mirror (raw_*/refined_* keys); a rejected map is said why.
    """
    analysis, params, found = computed_and_written(args, "mirror", lambda a: a.mirror_maps)
    say(args, f"mirror map of {len(found.refined)} vertices ({found.involution:.1%} of the refined map is an "
              f"involution, from {found.chosen} of {len(found.candidates)} starts); "
              f"{mirror_summary(found.reports['refined'])}; wrote {args.out}")
    finish(args, [args.out], **found.to_json(), parameters={**analysis.record(), "refine_k": params.refine_k})


def computed_and_written(args, command: str, method):
    """The options checked before any work, the shape read and analyzed with ``--refine-k`` eigenpairs, the
    analysis's ``method(analysis)(params, cache, context)`` (``Analysis.mirror_maps`` or ``.symmetries``) run with
    progress, and its npz form written to ``--out``; the analysis, the parameters and the result."""
    symmetry_params(args)
    claim_outputs(args, [args.out])
    from ...npz import write_npz
    from .runner import read_and_analyze, spectrum_cache, stages, symmetry_context

    analysis = read_and_analyze(args, refine=True)
    params = symmetry_params(args, analysis.shape.n_vertices)
    with stages(args, f"gisif {command} {analysis.shape.name}") as progress:
        found = method(analysis)(params, spectrum_cache(args), symmetry_context(args, progress))
    write_npz(args.out, found.as_arrays())
    return analysis, params, found


def mirror_summary(report) -> str:
    """One line about a refined mirror map's report: its numbers, accepted or why not and what to try."""
    from ...symmetry.mirror.report import ADVICE

    orientation = "n/a" if report.orientation is None else f"{report.orientation:+.2f}"
    line = (f"refined map fixes {report.fixed_fraction:.1%} of the area, orientation {orientation}, distortion "
            f"{report.distortion:.4f}*sqrt(area), confidence {report.confidence:.2f}")
    if report.tear is not None:
        line += f", tears {report.tear:.2%} of the edges, eigenspace residual {report.residual:.2f}"
    if report.probability is not None:
        line += f", acceptance probability {report.probability:.2f}"
    if report.accepted:
        return f"{line}, accepted as a mirror"
    return f"{line}, REJECTED as a mirror: {report.reason}; try {for_cli(ADVICE)}"


def run_symmetries(args) -> None:
    """Every intrinsic symmetry as a map, and the group they form.

    Every intrinsic symmetry found: a vertex map and a functional map (block diagonal on the eigenspaces) per
    element, its order, whether it reverses orientation, its fixed points and a confidence; the group's
    multiplication table and its point-group name. Writes an npz.
    """
    analysis, params, found = computed_and_written(args, "symmetries", lambda a: a.symmetries)
    dropped = found.params["dropped_residuals"]
    say(args, f"{found.order} symmetries, group {found.name} (closure error {found.closure_error:.3g})",
        *(f"  {e:3d}: order {found.orders[e]}, {'reverses' if found.reverses[e] else 'keeps'} orientation, "
          f"{found.fixed_points[e]} fixed vertices, confidence {found.confidence[e]:.3f}" for e in range(found.order)),
        *([f"  dropped {len(dropped)} map(s) that no group table holds together with these "
           f"(residuals {', '.join(f'{r:.3g}' for r in dropped)})"] if dropped else []),
        f"wrote {args.out}")
    finish(args, [args.out], **found.to_json(), parameters={**analysis.record(), "refine_k": params.refine_k})


def score_report(scores: dict, name: str) -> list[str]:
    """What ``gisif evaluate`` prints: a headline with the numbers a reader looks for first (the refined mirror's
    hit rate and all-pairs error with ``--pairs``, whether the refined map is accepted, orbit precision/recall),
    then one line per section, in words; the raw map is reported as the start the refinement begins from.

    Examples
    --------
    >>> report = {"accepted": True, "reason": "", "fixed_fraction": 0.1, "orientation": -1.0, "distortion": 1e-6,
    ...           "confidence": 1.0}
    >>> lines = score_report({"invariance": {"max": 1e-12, "median": 3e-14, "per_gisif": [0.0]},
    ...                       "orbit_precision": 1.0, "orbit_recall": 0.5, "segmentation_symmetry": 1.0,
    ...                       "mirror_maps": {"raw": {**report, "accepted": False, "reason": "it is a start"},
    ...                                       "refined": report}}, "bird")
    >>> print(*lines, sep=chr(10))
    bird: refined mirror accepted; orbits precision 1.000, recall 0.500
    invariance of the GISIFs under the true maps: max 1e-12, median 3e-14
    orbits: precision 1.000, recall 0.500; segmentation symmetry 1.000
    mirror, the start (raw SFD match): fixed 10.0%, orientation -1.00, distortion 1e-06*sqrt(area), confidence 1.00
    mirror, refined: fixed 10.0%, orientation -1.00, distortion 1e-06*sqrt(area), confidence 1.00, accepted
    """
    maps = scores.get("mirror_maps", {})
    refined = maps.get("refined", {})
    head = []
    if "mirror_hit_rate" in scores:
        head.append(f"refined mirror hit rate {scores['mirror_hit_rate']['refined']:.3f}, all-pairs error "
                    f"{scores['mirror_all_pairs']['refined']['mean_error']:.4f}*sqrt(area)")
    if refined:
        head.append("refined mirror " + ("accepted" if refined["accepted"] else f"REJECTED ({refined['reason']})"))
    head.append(f"orbits precision {scores['orbit_precision']:.3f}, recall {scores['orbit_recall']:.3f}")
    lines = [f"{name}: {'; '.join(head)}",
             f"invariance of the GISIFs under the true maps: max {scores['invariance']['max']:.3g}, median "
             f"{scores['invariance']['median']:.3g}",
             f"orbits: precision {scores['orbit_precision']:.3f}, recall {scores['orbit_recall']:.3f}; segmentation "
             f"symmetry {scores['segmentation_symmetry']:.3f}"]
    for key, what in (("raw", "the start (raw SFD match)"), ("refined", "refined")):
        if key in maps:
            lines.append(f"mirror, {what}: {_map_line(maps[key], verdict=key == 'refined')}")
    if "mirror_all_pairs" in scores:
        for key in ("raw", "refined"):
            pairs = scores["mirror_all_pairs"][key]
            lines.append(f"mirror, {key}, over the true pairs: hit rate {scores['mirror_hit_rate'][key]:.3f} (pairs "
                         f"apart), {pairs['hit_rate']:.3f} (all), mean error {pairs['mean_error']:.4f}*sqrt(area)")
    if "mirror_distortion" in scores:
        shown = ", ".join(f"{key} {value:.4f}" for key, value in scores["mirror_distortion"].items())
        lines.append(f"mirror maps' geodesic distortion (*sqrt(area)): {shown}")
    if "symmetries" in scores:
        found = scores["symmetries"]
        lines.append(f"symmetries: {found['recovered']} of {found['true']} true elements recovered, {found['found']} "
                     f"found, group {found['name']}, table {'right' if found['table_correct'] else 'wrong'}")
    return lines


def _map_line(report: dict, verdict: bool) -> str:
    orientation = "n/a" if report["orientation"] is None else f"{report['orientation']:+.2f}"
    line = (f"fixed {report['fixed_fraction']:.1%}, orientation {orientation}, distortion "
            f"{report['distortion']:.3g}*sqrt(area), confidence {report['confidence']:.2f}")
    if not verdict:
        return line
    return f"{line}, {'accepted' if report['accepted'] else 'rejected: ' + report['reason']}"


def _ground_truth(args, shape):
    """The ground-truth maps of ``shape`` and, with ``--pairs``, the pairs themselves."""
    from ...experiments.evaluate import pair_maps
    from ...shapes.io import read_symmetry, read_vts

    n = shape.n_vertices
    if not args.pairs:
        return read_symmetry(args.symmetry, n, shape)["perms"], None
    pairs = (read_vts(args.pairs[0]), read_vts(args.pairs[1]))
    if max(pairs[0].max(), pairs[1].max()) >= n or len(pairs[0]) != len(pairs[1]):
        raise ParameterError(f"{args.pairs[0]} and {args.pairs[1]} must list the same number of ids, "
                             f"all below {n + 1} (1-based)")
    return pair_maps(*pairs, n), pairs


def run_evaluate(args) -> None:
    """Scores against ground-truth symmetries.

    Invariance of every GISIF, orbit precision/recall over random sources, segmentation symmetry (K = 6), and
    with --pairs the mirror hit rate (raw and refined) and the mirror maps' isometric distortion (raw, refined
    and the pairs' own map); with --symmetry also the symmetries found by 'gisif symmetries' against the true
    group. Prints JSON and writes it with --out.
    """
    params = symmetry_params(args)
    claim_outputs(args, [args.out] if args.out else [])
    from ...experiments.evaluate import evaluate
    from .runner import read_and_analyze, spectrum_cache, stage_cores, stages, symmetry_context

    truth = {}

    def check(shape):
        truth["maps"], truth["pairs"] = _ground_truth(args, shape)  # checked before the analysis

    analysis = read_and_analyze(args, check, refine=True)
    params = symmetry_params(args, analysis.shape.n_vertices)
    maps, pairs = truth["maps"], truth["pairs"]
    with stages(args, f"gisif evaluate {analysis.shape.name}") as progress:
        scores = evaluate(analysis, maps, pairs, sources=args.sources, seed=args.seed, cache=spectrum_cache(args),
                          smoothing=args.smoothing, progress=progress, params=params,
                          threads=stage_cores(args, "symmetry"))
        if args.symmetry:
            from ...experiments.evaluate import symmetry_scores

            found = analysis.symmetries(params, spectrum_cache(args), symmetry_context(args, progress))
            scores["symmetries"] = symmetry_scores(found, maps, analysis.shape.V, analysis.spectrum.area)
    say(args, *score_report(scores, analysis.shape.name))
    if args.out:
        write_json(args.out, scores)
        say(args, f"wrote {args.out}")
    finish(args, [args.out] if args.out else [], **scores)
