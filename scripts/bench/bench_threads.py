"""Benchmark: the default thread count against ``--threads 1`` and ``--threads 2``, whole processes (issue 37).

Every row is a whole ``gisif`` process with an empty spectrum cache (``--no-cache``), timed from start to exit, in
paired runs whose order rotates with the repeat (default, 1, 2; then 1, 2, default; then 2, default, 1; …) so that
a drift of the machine, or running first in a round, affects each setting alike (use a multiple of 3 repeats):
``gisif analyze`` on FAUST 000 (5k vertices) and on it Loop-subdivided to 20k and 80k, ``gisif mirror`` on FAUST 000
and ``gisif symmetries`` on the bundled cone. ``--modes idle,busy``: ``busy`` runs two competing CPU-bound
processes (Python busy loops) beside each. Reported per command, size and mode: the median seconds of each setting
and the ratio of the default to ``--threads 1`` (the issue's target: at most 1.05), the median of the repeats' own
ratios (a repeat's default and ``--threads 1`` ran in the same round) and every run's seconds. Results:
``benchmarks/threads.{csv,json}``; nothing is asserted.

Run: ``python scripts/bench/bench_threads.py [--sizes 5k,20k,80k] [--modes idle,busy] [--repeats 3]
[--commands analyze,mirror,symmetries]``.
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # scripts/: common.py

import numpy as np
from common import FAUST_000, ROOT, experiment_parser, mesh_file, rotated, write_rows

SETTINGS = {"default": [], "threads 1": ["--threads", "1"], "threads 2": ["--threads", "2"]}


def commands(sizes: list[str], work: Path, out: Path) -> list[tuple[str, str, list[str]]]:
    """(command, size, argv) of every row."""
    rows = []
    for size in sizes:
        mesh = FAUST_000 if size == "5k" else mesh_file(size, work)
        rows.append(("analyze", size, ["analyze", str(mesh), "--k", "100", "--out", str(out / "a"), "--force"]))
    rows.append(("mirror", "5k", ["mirror", str(FAUST_000), "--out", str(out / "m.npz"), "--force"]))
    cone = ROOT / "data_synthetic" / "cone.off"
    rows.append(("symmetries", "338", ["symmetries", str(cone), "--out", str(out / "s.npz"), "--force"]))
    return rows


def seconds(argv: list[str]) -> float:
    start = time.perf_counter()
    subprocess.run([sys.executable, "-m", "gisif", *argv, "--no-cache", "--quiet"], check=True, capture_output=True)
    return time.perf_counter() - start


def busy(count: int) -> list[subprocess.Popen]:
    return [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(count)]


def main() -> None:
    parser = experiment_parser(__doc__, ROOT / "benchmarks")
    parser.add_argument("--sizes", default="5k,20k,80k", help="analyze sizes (5k: FAUST 000; default 5k,20k,80k)")
    parser.add_argument("--modes", default="idle,busy", help="idle and/or busy (two competing processes)")
    parser.add_argument("--repeats", type=int, default=3, help="paired runs per setting, in rotated order (default 3)")
    parser.add_argument("--commands", default="analyze,mirror,symmetries",
                        help="the commands timed (default analyze,mirror,symmetries)")
    parser.add_argument("--work", type=Path, default=Path(tempfile.gettempdir()) / "gisif-bench",
                        help="where the subdivided meshes are kept")
    args = parser.parse_args()
    wanted = args.commands.split(",")
    unknown = set(wanted) - {"analyze", "mirror", "symmetries"}
    if unknown:
        parser.error(f"--commands: {', '.join(sorted(unknown))} is not one of analyze, mirror, symmetries")
    args.work.mkdir(parents=True, exist_ok=True)
    rows = []
    with tempfile.TemporaryDirectory() as folder:
        for mode in args.modes.split(","):
            sizes = args.sizes.split(",") if "analyze" in wanted else []
            for command, size, argv in commands(sizes, args.work, Path(folder)):
                if command not in wanted:
                    continue
                competitors = busy(2) if mode == "busy" else []
                try:
                    times = {name: [] for name in SETTINGS}
                    for repeat in range(args.repeats):
                        for name in rotated(list(SETTINGS), repeat):
                            times[name].append(seconds(argv + SETTINGS[name]))
                finally:
                    for process in competitors:
                        process.kill()
                        process.wait()
                row = {"command": command, "size": size, "mode": mode, "repeats": args.repeats,
                       **{f"{name} s": round(float(np.median(t)), 2) for name, t in times.items()}}
                row["default / threads 1"] = round(row["default s"] / row["threads 1 s"], 3)
                row["pairs: default / threads 1"] = round(float(np.median(np.divide(times["default"],
                                                                                    times["threads 1"]))), 3)
                row.update({f"{name} runs": [round(x, 3) for x in t] for name, t in times.items()})
                rows.append(row)
                print(row, flush=True)
                write_rows(rows, args.out, "threads")


if __name__ == "__main__":
    main()
