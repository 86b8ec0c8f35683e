"""Benchmark: start-up time of the command and of the library (whole processes, as a user times them).

Targets: ``gisif --help``, ``gisif --version`` (issue 29), every ``gisif COMMAND --help`` and every refusal that
needs no shape data (an existing output, a bad option; issue 37) at most 0.3 s, ``import gisif`` at most 0.5 s.
Each is the median wall time of ``--repeats`` whole processes, beside a bare ``python -c pass`` (the floor
that no package can go below); ``import gisif`` is also measured inside the process by ``python -X importtime``.
The first library call that needs numerical work loads numpy, scipy and libigl: ``from gisif import analyze``
shows that cost (reported, no target). Writes ``benchmarks/startup.csv`` and ``.json`` and exits with status 1
when a target is missed.
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # scripts/: common.py

from common import ROOT, write_rows

#: Every command, for its ``--help``.
COMMANDS = ("analyze", "groups", "repair", "demo", "batch", "orbits", "segment", "mirror", "symmetries", "evaluate",
            "render", "view", "perturb", "synth", "cache")


def cases(folder: Path) -> list[tuple[str, list[str], float | None, int]]:
    """What is timed: label, command line, target in seconds (None: reported only), expected exit status. The
    refusals run on the bundled star and outputs that exist in ``folder``."""
    shape, old = str(folder / "star.off"), str(folder / "old.npz")
    refusals = {"mirror, existing --out": ["mirror", shape, "--out", old],
                "symmetries, existing --out": ["symmetries", shape, "--out", old],
                "analyze, existing results": ["analyze", shape, "--out", str(folder)],
                "perturb, existing --out": ["perturb", shape, "--noise", "0.1", "--out", str(folder / "old.off")],
                "mirror --k 0": ["mirror", shape, "--k", "0", "--out", old]}
    return [("python -c pass", [sys.executable, "-c", "pass"], None, 0),
            ("gisif --version", ["gisif", "--version"], 0.3, 0),
            ("gisif --help", ["gisif", "--help"], 0.3, 0),
            ("import gisif", [sys.executable, "-c", "import gisif"], 0.5, 0),
            ("from gisif import analyze", [sys.executable, "-c", "from gisif import analyze"], None, 0),
            *((f"gisif {name} --help", ["gisif", name, "--help"], 0.3, 0) for name in COMMANDS),
            *((f"refused: {label}", ["gisif", *argv], 0.3, 2) for label, argv in refusals.items())]


def refusal_folder() -> Path:
    """A folder with the bundled star and the outputs the refusals find existing."""
    folder = Path(tempfile.mkdtemp(prefix="gisif-startup-"))
    shutil.copy(ROOT / "data_synthetic" / "star.off", folder / "star.off")
    for name in ("old.npz", "old.off", "star.npz", "star.ply", "star.json"):
        (folder / name).write_text("kept")
    return folder


def gisif_command() -> list[str]:
    """The installed ``gisif`` script beside this Python (as a user runs it), else ``python -m gisif``."""
    script = Path(sys.executable).with_name("gisif")
    return [str(script)] if script.exists() else [sys.executable, "-m", "gisif"]


def wall_seconds(argv: list[str], repeats: int, status: int = 0) -> list[float]:
    """Wall times of ``repeats`` whole processes running ``argv`` (output discarded; another exit status than
    ``status`` stops the run)."""
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        run = subprocess.run(argv, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, cwd=ROOT)
        times.append(time.perf_counter() - start)
        if run.returncode != status:
            raise SystemExit(f"{' '.join(argv)}: exit status {run.returncode}, expected {status}: {run.stderr!r}")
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
    folder = refusal_folder()
    for label, argv, target, status in cases(folder):
        argv = gisif_command() + argv[1:] if argv[0] == "gisif" else argv
        times = wall_seconds(argv, args.repeats, status)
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
    shutil.rmtree(folder)
    write_rows(rows, args.out, "startup")
    print(f"load {' '.join(load)} on {os.cpu_count()} cores, gisif run as {' '.join(gisif_command())}")
    if missed:
        print(f"missed: {', '.join(missed)}")
    return 1 if missed else 0


if __name__ == "__main__":
    sys.exit(main())
