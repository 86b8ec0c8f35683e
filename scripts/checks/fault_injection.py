"""Fault injection, the slow part: the adversarial probe's classes, long property-based fuzzing, and a
kill-at-random-moments loop.

1. Probe: the reproductions of ``tests/test_faults_probe.py`` and the claim tests of ``tests/test_faults.py``
   (issue 32) and of issue 35's (``PROBE_TESTS``), slow ones included, counted per class of defect
   (``PROBE_CLASSES``).
2. Fuzzing: the hypothesis tests of ``tests/test_faults.py`` (readers, parameters, cache damage)
   with ``--examples`` cases each (default 400, three tests: 1200 cases).
3. Kills: ``--kills`` runs (default 20) of ``gisif analyze`` and ``gisif batch --jobs 2``, alternating,
   each sent SIGKILL or SIGTERM at a random moment (seeded) of its run. After each: every result set
   is complete and valid, absent, or without its manifest and refused by ``read_analysis`` (a commit cut
   between renames), no process of the run is left, and a rerun succeeds, leaves every set complete and
   leaves no stage folder or claim file.

Writes ``OUT/fault_injection.json`` and ``.csv`` (default ``benchmarks``); see
docs/experiments/fault_injection.md. Exit status 1 when a check failed.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # scripts/: common.py

import numpy as np

from common import ROOT, experiment_parser, write_rows
from gisif.analysis.saved import read_analysis
from gisif.shapes.io import read_shape, write_mesh
from gisif.synthetic import sphere, star
from gisif.system import alive, descendants

ENV = {**os.environ, "PYTHONPATH": str(ROOT)}
RESULT_SUFFIXES = (".npz", ".ply", ".json")


def out_of(kind: str, work: Path) -> Path:
    """The output folder of one kind of run (analyze and batch apart: batch never replaces analyze's results)."""
    return work / f"out-{kind}"


def command(kind: str, work: Path) -> list[str]:
    """The command line of one run: ``analyze`` of a 2562-vertex sphere, or ``batch`` of six small shapes."""
    gisif = [sys.executable, "-m", "gisif"]
    if kind == "analyze":
        return gisif + ["analyze", str(work / "in" / "s4.off"), "--k", "100", "--out", str(out_of(kind, work)),
                        "--force"]
    return gisif + ["batch", str(work / "in"), "--k", "40", "--out", str(out_of(kind, work)), "--jobs", "2"]


def make_inputs(work: Path) -> None:
    """The input shapes: sphere(4) for analyze, plus five small shapes that batch also analyzes."""
    (work / "in").mkdir(parents=True, exist_ok=True)
    shapes = {"s4": sphere(4), "s2": sphere(2), "s3": sphere(3), "t1": star(1), "t2": star(2), "s1": sphere(1)}
    for name, symmetric in shapes.items():
        write_mesh(work / "in" / f"{name}.off", symmetric.shape, force=True)


def result_problems(out: Path, inputs: Path, incomplete_allowed: bool = True) -> list[str]:
    """Result sets that are neither complete and valid, nor absent, nor incomplete in the one way a commit
    cut short leaves them: without their manifest (``STEM.json``, renamed last), which ``read_analysis``
    must then refuse (with ``incomplete_allowed=False``, after a rerun, that is a problem too)."""
    problems = []
    stems = {p.name.split(".")[0] for p in out.glob("*") if p.suffix in RESULT_SUFFIXES and p.name[0] != "."}
    for stem in sorted(stems - {"summary"}):
        present = [s for s in RESULT_SUFFIXES if (out / f"{stem}{s}").is_file()]
        try:
            read_analysis(out / f"{stem}.npz", read_shape(inputs / f"{stem}.off"))
            json.loads((out / f"{stem}.json").read_text())
            readable = True
        except Exception:  # any failure to read back is what this loop looks for
            readable = False
        if ".json" not in present and incomplete_allowed and not readable:
            continue  # cut short between renames: no manifest, and refused as incomplete
        if len(present) != len(RESULT_SUFFIXES) or not readable:
            problems.append(f"{stem}: {', '.join(present)}, {'readable' if readable else 'unreadable'}")
    return problems


def incomplete_sets(out: Path) -> int:
    """Result sets a commit cut short left without their manifest (``STEM.json``)."""
    return sum(not p.with_suffix(".json").exists() for p in out.glob("*.npz") if p.name[0] != ".")


def duration(kind: str, work: Path) -> float:
    """Seconds of one uninterrupted run (the window the kill times are drawn from)."""
    start = time.perf_counter()
    subprocess.run(command(kind, work), env=ENV, capture_output=True, check=True)
    return time.perf_counter() - start


def one_kill(kind: str, work: Path, signum: int, delay: float) -> dict:
    """Run, send ``signum`` after ``delay`` seconds, check what is left, rerun, check again."""
    run = subprocess.Popen(command(kind, work), env=ENV, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                           text=True)
    seen: set[int] = set()
    end = time.perf_counter() + delay
    while time.perf_counter() < end and run.poll() is None:
        seen |= descendants(run.pid)
        time.sleep(0.02)
    finished_first = run.poll() is not None
    if not finished_first:
        run.send_signal(signum)
    _, stderr = run.communicate(timeout=60)
    time.sleep(1.0)
    orphans = alive(seen)
    for pid in orphans:
        os.kill(pid, signal.SIGKILL)
    left = result_problems(out_of(kind, work), work / "in")
    cut = incomplete_sets(out_of(kind, work))
    rerun = subprocess.run(command(kind, work), env=ENV, capture_output=True, text=True, timeout=600)
    leftovers = [p.name for p in out_of(kind, work).glob(".*") if p.name.endswith((".stage", ".claim"))]
    after = result_problems(out_of(kind, work), work / "in", incomplete_allowed=False)
    ok = not orphans and not left and rerun.returncode == 0 and not after and not leftovers and \
        "Traceback" not in stderr + rerun.stderr
    return {"kind": kind, "signal": signal.Signals(signum).name, "delay_s": round(delay, 3),
            "finished_before_signal": finished_first, "exit": run.returncode, "workers_seen": len(seen),
            "orphans": len(orphans), "bad_results": "; ".join(left), "sets_without_manifest": cut,
            "rerun_exit": rerun.returncode,
            "bad_after_rerun": "; ".join(after), "leftovers_after_rerun": len(leftovers), "ok": ok,
            "stderr_tail": "" if ok else (stderr + rerun.stderr)[-600:]}


def kill_loop(kills: int, seed: int, work: Path) -> list[dict]:
    """``kills`` runs alternating analyze/batch and SIGKILL/SIGTERM at seeded random moments."""
    rng = np.random.default_rng(seed)
    make_inputs(work)
    windows = {kind: duration(kind, work) for kind in ("analyze", "batch")}
    rows = []
    for i in range(kills):
        kind = ("analyze", "batch")[i % 2]
        signum = (signal.SIGKILL, signal.SIGTERM)[(i // 2) % 2]
        if kind == "batch":
            for path in out_of(kind, work).glob("*"):
                if path.is_file():
                    path.unlink()  # let each batch run have shapes to compute
        row = one_kill(kind, work, signum, float(rng.uniform(0.05, 1.1) * windows[kind]))
        rows.append(row)
        print(f"{i + 1:2d} {kind:7s} {row['signal']:7s} at {row['delay_s']:6.2f} s: "
              f"{'ok' if row['ok'] else 'FAILED ' + json.dumps(row)}", flush=True)
    return rows


#: The adversarial probe's classes of defect (issue 32) and the tests that reproduce them (name prefixes).
PROBE_CLASSES = {
    "--json=FILE replaced the input, a device or a file": ("test_json_",),
    "the cache touched files that are not its own": ("test_cache_clear", "test_eviction", "test_odd_cache_caps",
                                                     "test_a_consistently_forged", "test_an_older_untagged_cache"),
    "batch names outside --out or on its own files": ("test_batch_",),
    "outputs not claimed before the work, sets renamed one by one": (
        "test_a_command_refuses", "test_a_file_created_during", "test_a_folder_in_the_way", "test_a_commit_cut",
        "test_a_json_beside"),
    "claims judged by process id": ("test_a_claim_is_judged", "test_a_second_claim"),
    "writes through planted links, chmod by name": ("test_a_planted_link", "test_temporaries_live"),
    "hangs and orphaned workers": ("test_a_stopped_sliced", "test_a_killed_batch_worker", "test_a_stopped_dask"),
    "tracebacks instead of one line": ("test_odd_options", "test_a_closed_or_full", "test_odd_face_arrays",
                                       "test_names_that_look", "test_a_solve_that_cannot_fit"),
    "wrong results accepted silently": ("test_a_tampered_result", "test_a_zip_bomb", "test_evaluate_refuses",
                                        "test_points_on_a_line", "test_a_complex_npy", "test_ply_face_ids"),
    # issue 35
    "--json-out naming another output of the run": ("test_json_out_",),
    "claims taken through planted links": ("test_a_planted_claim_file", "test_a_dead_runs_claim",
                                           "test_writes_through_the_cache"),
    "names from data that became paths": ("test_a_shape_name", "test_write_analysis_writes_only",
                                          "test_from_trimesh_takes_no_path"),
    "consistently tampered results read as results": ("test_an_edit_that_keeps", "test_a_next_eigenvalue",
                                                      "test_float_faces", "test_reversed_group_values",
                                                      "test_a_json_group_table", "test_check_false",
                                                      "test_an_unedited"),
    "sidecars and manifest rows trusted": ("test_a_sidecar_that_is_not", "test_the_true_group_is_read",
                                           "test_an_edited_manifest_row"),
    "parameters clamped silently": ("test_refine_k_out_of_range",),
    "numpy and Python errors from inside the library": ("test_bad_arguments_raise", "test_every_public_name",
                                                        "test_a_parameter_error_names"),
    "bad values accepted": ("test_values_once_accepted",),
    "small holes (names, formats, notes, estimates)": ("test_out_dash", "test_a_mesh_output_of_an_unwritable",
                                                       "test_k_beyond_the_shape", "test_a_library_advice",
                                                       "test_batch_says_what", "test_a_truncated_binary_stl"),
}
#: The test modules of the probe's classes, and single tests of other modules.
PROBE_TESTS = ("test_faults_probe.py", "test_faults.py", "test_cli_outputs.py", "test_files.py", "test_saved.py",
               "test_api_arguments.py", "test_io.py", "test_batch.py::test_an_edited_manifest_row_is_not_reported",
               "test_cli.py::test_refine_k_out_of_range_is_refused_before_any_solve_and_the_value_used_is_recorded")


class _Outcomes:
    """A pytest plugin that keeps each test's outcome."""

    def __init__(self):
        self.outcomes: dict[str, str] = {}

    def pytest_runtest_logreport(self, report):
        if report.when == "call" or report.outcome != "passed":
            self.outcomes[report.nodeid] = report.outcome


def _class_of(test: str) -> str | None:
    """The class whose longest prefix ``test`` starts with (``test_json_out_`` is not ``test_json_``'s)."""
    matches = [(len(prefix), name) for name, prefixes in PROBE_CLASSES.items() for prefix in prefixes
               if test.startswith(prefix)]
    return max(matches)[1] if matches else None


def probe() -> list[dict]:
    """Run the probe's reproductions (slow ones too) and count passed and failed tests per class."""
    import pytest

    outcomes = _Outcomes()
    pytest.main(["-q", "-p", "no:cacheprovider", *(str(ROOT / "tests" / name) for name in PROBE_TESTS),
                 "-k", "not fuzz"], plugins=[outcomes])
    rows = []
    named = {node.split("::", 1)[1]: outcome for node, outcome in outcomes.outcomes.items()}
    owner = {test: _class_of(test) for test in named}
    for name in PROBE_CLASSES:
        tests = {t: o for t, o in named.items() if owner[t] == name}
        rows.append({"class": name, "tests": len(tests), "passed": sum(o == "passed" for o in tests.values()),
                     "failed": sorted(t for t, o in tests.items() if o != "passed")})
    prefixes = tuple(p for group in PROBE_CLASSES.values() for p in group)
    unclassified = [node.split("::", 1)[1] for node in outcomes.outcomes
                    if "test_faults_probe" in node and not node.split("::", 1)[1].startswith(prefixes)]
    return rows + ([{"class": "unclassified", "tests": len(unclassified), "passed": 0, "failed": unclassified}]
                   if unclassified else [])


def fuzz(examples: int) -> dict:
    """Run the fuzz tests of tests/test_faults.py with ``examples`` hypothesis cases each."""
    start = time.perf_counter()
    result = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-k", "fuzz",
                             str(ROOT / "tests" / "test_faults.py")], cwd=ROOT, capture_output=True, text=True,
                            env={**ENV, "GISIF_FUZZ_EXAMPLES": str(examples)})
    tests = result.stdout.count("passed") and int(result.stdout.rsplit(" passed", 1)[0].split()[-1])
    return {"fuzz_tests": tests, "cases": tests * examples, "ok": result.returncode == 0,
            "seconds": round(time.perf_counter() - start, 1), "output": result.stdout[-2000:]}


def main() -> int:
    parser = experiment_parser(__doc__, ROOT / "benchmarks")
    parser.add_argument("--examples", type=int, default=400, help="hypothesis cases per fuzz test (default 400)")
    parser.add_argument("--kills", type=int, default=20, help="runs interrupted at random moments (default 20)")
    parser.add_argument("--seed", type=int, default=20)
    parser.add_argument("--work", type=Path, default=None, help="scratch folder (default a new temporary one)")
    parser.add_argument("--no-probe", dest="probe", action="store_false",
                        help="skip the probe's reproductions (issue 32)")
    args = parser.parse_args()
    import tempfile

    work = args.work or Path(tempfile.mkdtemp(prefix="gisif-faults-"))
    start = time.perf_counter()
    classes = probe() if args.probe else []
    for row in classes:
        print(f"probe: {row['class']}: {row['passed']} of {row['tests']} tests pass"
              f"{'; failed: ' + ', '.join(row['failed']) if row['failed'] else ''}")
    if classes:
        write_rows([{**row, "failed": " ".join(row["failed"])} for row in classes], args.out, "fault_probe")
    fuzzed = fuzz(args.examples) if args.examples else {"cases": 0, "ok": True}
    print(f"fuzzing: {fuzzed['cases']} cases, {'ok' if fuzzed['ok'] else 'FAILED'}\n{fuzzed.get('output', '')}")
    rows = kill_loop(args.kills, args.seed, work) if args.kills else []
    write_rows(rows or [{"ok": True}], args.out, "fault_injection")
    failed = [r for r in rows if not r["ok"]]
    print(f"kills: {len(rows)} runs, {len(failed)} failed; {time.perf_counter() - start:.0f} s in all")
    return 0 if fuzzed["ok"] and not failed and not any(row["failed"] for row in classes) else 1


if __name__ == "__main__":
    sys.exit(main())
