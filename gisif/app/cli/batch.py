"""``gisif batch``: many shapes on local processes or a Dask cluster."""

from __future__ import annotations

import sys

from .messages import for_cli
from .arguments import add_analysis_options, command, folder, integer, params_from, require_extra
from .outputs import claim_outputs, finish, refuse_repeated, say


def register(commands) -> None:
    p = command(commands, run_batch)
    p.add_argument("inputs", nargs="+", help="shape files, folders (searched recursively) or glob patterns")
    add_analysis_options(p)
    p.add_argument("--out", type=folder, required=True, help="output folder")
    p.add_argument("--jobs", type=integer(1), default=None, help="local worker processes (default: one per core)")
    p.add_argument("--scheduler", default=None, help="address of an existing Dask scheduler, tcp://host:port")
    p.add_argument("--dask-workers", type=integer(1), default=None, help="start a local Dask cluster with N workers")
    p.add_argument("--evaluate", action="store_true",
                   help="score GISIF invariance against ground truth found beside each shape "
                        "(NAME.vts + NAME.sym.vts, or FILE.symmetry.npz)")
    p.add_argument("--force", action="store_true", help="redo shapes whose results exist")


def claim_summary_files(args) -> None:
    """Claim the batch's summary files (rewritten by every run): a second batch on the same folder fails at once.
    The result files of every shape are recorded as outputs too (``refuse_repeated``; the worker that writes
    them claims them), so that no other output of the run (``--json-out``) names one of them."""
    from ..batch_files import expand_inputs, result_paths

    claim_outputs(args, [args.out / "summary.csv", args.out / "summary.json"], force=True, role="a batch summary")
    planned = [path for name in expand_inputs(args.inputs, args.out).values()
               for path in result_paths(args.out, name).values()]
    refuse_repeated(args, planned, "a result of the batch")


def run_batch(args) -> int:
    """Analyze many shapes on local processes or a Dask cluster.

    Run analyze on every shape in INPUTS (files, folders, globs) into DIR, skipping shapes whose results exist
    with the same parameters (a manifest of the input's hash, the parameters and the outputs' checksums must
    match; otherwise the shape is redone and said so). A shape in a folder writes DIR/PATH-IN-FOLDER.*.
    Writes DIR/summary.csv and DIR/summary.json. Exit status 0 when every shape succeeded, 1 otherwise, 130/143
    when stopped by Ctrl-C/SIGTERM (finished shapes and the summary are kept). Shapes of several components are
    analyzed on their largest one.
    """
    from tqdm import tqdm

    from ...spectral.cache import default_cache_dir
    from ...system import machine_cores
    from ..batch import BatchParams, run
    from ..batch_files import left_out

    if args.scheduler or args.dask_workers:
        require_extra(args, "batch", "batch --scheduler/--dask-workers")
    cores = machine_cores()
    for option, asked in (("--jobs", args.jobs), ("--threads", args.threads)):
        if asked is not None and asked > cores:
            print(f"note: {option} {asked} is more than the {cores} cores this process may use; using {cores}",
                  file=sys.stderr)
    jobs = None if args.jobs is None else min(args.jobs, cores)
    cache = None if args.no_cache else str(default_cache_dir())
    params = BatchParams(params_from(args), evaluate=args.evaluate, threads=min(args.threads or 1, cores), cache=cache)
    claim_summary_files(args)
    hidden = left_out(args.inputs, args.out)["hidden"]
    if hidden:
        print(f"note: left out {hidden} hidden shape file(s) (a name or folder starting with '.'); rename them to "
              "analyze them", file=sys.stderr)
    bars = []  # made when the first shape is done, so that an error before it stays one line
    failures = 0

    def progress(row: dict) -> None:
        nonlocal failures
        if not bars:
            bars.append(tqdm(unit="shape", desc="gisif batch", file=sys.stderr, disable=args.quiet, mininterval=0.5))
        bar = bars[0]
        failures += row["status"] == "failed"
        bar.update(1)
        bar.set_postfix(failed=failures)
        if row.get("redone"):
            bar.write(f"redone: {row['shape']}: {row['redone']}", file=sys.stderr)
        if row["status"] == "failed":
            bar.write(f"failed: {row['shape']}: {for_cli(row['error'])}", file=sys.stderr)

    try:
        rows = run(args.inputs, args.out, params, jobs=jobs, scheduler=args.scheduler,
                   dask_workers=args.dask_workers, force=args.force, progress=progress)
    finally:
        for bar in bars:
            bar.close()
    counts = {status: sum(r["status"] == status for r in rows) for status in ("done", "skipped", "failed")}
    say(args, f"{len(rows)} shapes: {counts['done']} done, {counts['skipped']} skipped, {counts['failed']} failed",
        f"wrote {args.out / 'summary.csv'} and {args.out / 'summary.json'}")
    finish(args, [args.out / "summary.csv", args.out / "summary.json"], inputs=args.inputs, **counts, shapes=rows)
    return 1 if counts["failed"] else 0
