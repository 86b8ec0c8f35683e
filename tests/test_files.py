"""gisif.files: claims are created exclusively and never taken through a link (issue 35, item 2: a hard link at a
claim path truncated a file outside the output folder)."""

import os
import signal
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from gisif.errors import OutputExistsError
from gisif.files import claim, lock_path, write_json
from gisif.spectral.cache import CacheWarning, SpectrumCache
from gisif.spectral.spectrum import Spectrum

from .runs import ROOT, default_sigint


def _planted(tmp_path, kind: str):
    """A claim path holding a link to a file outside the output folder (or a FIFO); returns the victim's path."""
    outside = tmp_path / "outside" / "v.txt"
    outside.parent.mkdir()
    outside.write_text("keep")
    target = tmp_path / "o" / "cone.npz"
    target.parent.mkdir()
    planted = lock_path(target)
    if kind == "hard link":
        os.link(outside, planted)
    elif kind == "symbolic link":
        planted.symlink_to(outside)
    else:
        os.mkfifo(planted)
    return target, outside


@pytest.mark.parametrize("kind", ["hard link", "symbolic link", "fifo"])
def test_a_planted_claim_file_is_refused_and_nothing_outside_is_touched(tmp_path, kind):
    target, outside = _planted(tmp_path, kind)
    with pytest.raises(OutputExistsError, match="not one gisif made"):
        with claim([target]):
            pass
    assert outside.read_text() == "keep"
    assert not target.exists()


def test_a_dead_runs_claim_file_is_taken_and_removed(tmp_path):
    target = tmp_path / "a.json"
    lock_path(target).write_text("pid 1 on elsewhere")  # as a killed run leaves it
    write_json(target, {"k": 1})
    assert target.is_file() and not lock_path(target).exists()


def test_writes_through_the_cache_refuse_a_planted_claim(tmp_path):
    cache = SpectrumCache(tmp_path / "cache")
    spectrum = Spectrum(np.zeros(1), np.ones((3, 1)), np.ones(3), {"complete": True})
    cache.put("0" * 32, spectrum)  # the cache's folder and its tag
    outside = tmp_path / "v.txt"
    outside.write_text("keep")
    os.link(outside, lock_path(cache.path("1" * 32)))
    with pytest.warns(CacheWarning, match="not one gisif made"):
        cache.put("1" * 32, spectrum)
    assert outside.read_text() == "keep"


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGINT])
def test_a_signal_during_the_renames_waits_until_the_whole_set_is_in_place(tmp_path, signum):
    """A batch worker stopped while it renamed a shape's set left files without their manifest, and the rerun took
    them for another command's results; now the signal is delivered after the last rename."""
    script = textwrap.dedent(f"""
        import os, signal, sys
        from pathlib import Path
        from gisif import files
        rename = os.replace
        def interrupted(src, dst):
            rename(src, dst)
            os.kill(os.getpid(), {int(signum)})  # the signal arrives after the first rename
        files.os.replace = interrupted
        out = Path(sys.argv[1])
        with files.staged([out / "s.npz", out / "s.json", out / "s.manifest.json"]) as paths:
            for path in paths:
                path.write_text(path.name)
        print("not reached")
    """)
    done = subprocess.run([sys.executable, "-c", script, str(tmp_path)], capture_output=True, text=True, timeout=60,
                          env={**os.environ, "PYTHONPATH": str(ROOT)}, preexec_fn=default_sigint)
    assert "not reached" not in done.stdout
    assert done.returncode in (-signum, 1), done.stderr  # killed by SIGTERM, or KeyboardInterrupt's exit status
    # (a SIGTERM leaves its claims and stage folder behind, hidden: the next claim of these names removes them)
    assert sorted(p.name for p in tmp_path.iterdir() if not p.name.startswith(".")) == [
        "s.json", "s.manifest.json", "s.npz"]
    assert (tmp_path / "s.manifest.json").read_text() == "s.manifest.json"
