"""The example scripts in examples/ run as a user runs them (small k), and say what they should."""

from __future__ import annotations

import os
import re
import subprocess
import sys

import pytest

from .conftest import ROOT, needs_viewer

EXAMPLES = ROOT / "examples"


def example(name: str, *args, cwd) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.run([sys.executable, str(EXAMPLES / f"{name}.py"), "--k", "30", *map(str, args)], cwd=cwd,
                          capture_output=True, text=True, env=env, timeout=600)


def test_every_example_is_tested():
    assert sorted(p.stem for p in EXAMPLES.glob("*.py")) == ["analyze_and_render", "batch", "mirror_transfer",
                                                              "orbits"]


@needs_viewer
def test_analyze_and_render(tmp_path):
    done = example("analyze_and_render", "--out", tmp_path, cwd=tmp_path)
    if done.returncode and "EGL" in done.stderr:
        pytest.skip("no EGL")
    assert done.returncode == 0, done.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["star.json", "star.npz", "star.ply", "star_gisifs.png"]


def test_mirror_transfer(tmp_path):
    done = example("mirror_transfer", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    refined = float(re.search(r"refined map: ([\d.]+)%", done.stdout).group(1))
    error = float(re.search(r"relative error ([\d.e+-]+)", done.stdout).group(1))
    assert refined > 90 and error < 0.1  # measured: 100% and 0


def test_orbits(tmp_path):
    done = example("orbits", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    rows = re.findall(r"(\d+) points found, (\d+) in its exact orbit, (\d+) in both", done.stdout)
    assert len(rows) == 3 and all(found == exact == both for found, exact, both in rows)


def test_batch(tmp_path):
    done = example("batch", "--out", tmp_path, cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    first, second = re.findall(r"(?:first|second) run: (.*)", done.stdout)
    assert first.count(" done") == 4 and second.count(" skipped") == 4
    assert (tmp_path / "results" / "summary.csv").is_file()
