"""Benchmark: start-up time of the command and of the library (whole processes, as a user times them).

Targets (issue 29): ``gisif --help`` and ``gisif --version`` at most 0.3 s, ``import gisif`` at most 0.5 s.
Each is the median wall time of ``--repeats`` whole processes, beside a bare ``python -c pass`` (the floor
that no package can go below); ``import gisif`` is also measured inside the process by ``python -X importtime``.
The first library call that needs numerical work loads numpy, scipy and libigl: ``from gisif import analyze``
and ``gisif analyze --help`` show that cost (reported, no target). Writes ``benchmarks/startup.csv`` and
``.json`` and exits with status 1 when a target is missed.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # scripts/: common.py

from common import ROOT, write_rows

#: What is timed: label, command line, target in seconds (None: reported only).
CASES = (
    ("python -c pass", [sys.executable, "-c", "pass"], None),
    ("gisif --version", ["gisif", "--version"], 0.3),
    ("gisif --help", ["gisif", "--help"], 0.3),
    ("import gisif", [sys.executable, "-c", "import gisif"], 0.5),
    ("from gisif import analyze", [sys.executable, "-c", "from gisif import analyze"], None),
    ("gisif analyze --help", ["gisif", "analyze", "--help"], None),
)


def gisif_command() -> list[str]:
    """The installed ``gisif`` script beside this Python (as a user runs it), else ``python -m gisif``."""
    script = Path(sys.executable).with_name("gisif")
    return [str(script)] if script.exists() else [sys.executable, "-m", "gisif"]


def wall_seconds(argv: list[str], repeats: int) -> list[float]:
    """Wall times of ``repeats`` whole processes running ``argv`` (output discarded; a failure stops the run)."""
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        subprocess.run(argv, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, cwd=ROOT)
        times.append(time.perf_counter() - start)
    return times


def import_seconds() -> float:
    """Seconds ``import gisif`` takes inside the process, by ``python -X importtime`` (its cumulative column)."""
    run = subprocess.run([sys.executable, "-X", "importtime", "-c", "import gisif"], check=True,
                         capture_output=True, text=True, cwd=ROOT)
    line = next(line for line in reversed(run.stderr.splitlines()) if line.rstrip().endswith("| gisif"))
    return int(line.split("|")[1]) / 1e6


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "benchmarks")
    parser.add_argument("--repeats", type=int, default=11)
    args = parser.parse_args()
    rows, missed = [], []
    for label, argv, target in CASES:
        argv = gisif_command() + argv[1:] if argv[0] == "gisif" else argv
        times = wall_seconds(argv, args.repeats)
        row = {"what": label, "median_s": round(statistics.median(times), 3), "min_s": round(min(times), 3),
               "max_s": round(max(times), 3), "target_s": target, "repeats": args.repeats}
        if target is not None:
            row["met"] = row["median_s"] <= target
            missed += [] if row["met"] else [label]
        rows.append(row)
        print(row, flush=True)
    rows.append({"what": "import gisif (-X importtime)", "median_s": round(import_seconds(), 4), "target_s": 0.5})
    rows[-1]["met"] = rows[-1]["median_s"] <= 0.5
    print(rows[-1])
    load = Path("/proc/loadavg").read_text().split()[:3] if Path("/proc/loadavg").exists() else ["?"]
    for row in rows:
        row["load"] = " ".join(load)
        row["cpus"] = os.cpu_count()
    write_rows(rows, args.out, "startup")
    print(f"load {' '.join(load)} on {os.cpu_count()} cores, gisif run as {' '.join(gisif_command())}")
    if missed:
        print(f"missed: {', '.join(missed)}")
    return 1 if missed else 0


if __name__ == "__main__":
    sys.exit(main())
