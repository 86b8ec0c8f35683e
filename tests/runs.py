"""Running gisif as a user would, for the fault suites: the command in a fresh process, its one error line, a
claim held by another process."""

import contextlib
import os
import signal
import subprocess
import sys
from pathlib import Path

from gisif import Params
from gisif.app.batch import BatchParams

#: Eigenpairs of the tiny shapes the fault suites analyze.
K = 12
PARAMS = BatchParams(Params(k=K, m=4))
ROOT = Path(__file__).resolve().parents[1]


def cli(*args, timeout=120, cache=None, variables=None, **kwargs):
    """``python -m gisif ARGS`` in a fresh process (this worktree first on the path; ``cache``: GISIF_CACHE_DIR;
    ``variables``: more environment variables)."""
    env = {**os.environ, "PYTHONPATH": str(ROOT), **({"GISIF_CACHE_DIR": str(cache)} if cache else {}),
           **(variables or {})}
    return subprocess.run([sys.executable, "-m", "gisif", *map(str, args)], capture_output=True, text=True,
                          timeout=timeout, env=env, **kwargs)


def one_error_line(result) -> str:
    lines = result.stderr.strip().splitlines()
    assert result.returncode == 2, result.stderr
    assert len(lines) == 1 and lines[0].startswith("gisif: error: "), result.stderr
    assert "Traceback" not in result.stderr
    return lines[0]


#: A child process that claims the file ``sys.argv[1]`` (as a gisif run does), says so, and waits.
HOLD_CLAIM = ("import sys, time\nfrom gisif.files import claim\n"
              "held = claim([sys.argv[1]], force=True)\nheld.__enter__()\n"
              "print('held', flush=True)\ntime.sleep(120)\n")


@contextlib.contextmanager
def claimed_elsewhere(path: Path):
    """Another process holding the claim on ``path``; yields it (kill it to end the claim as a crash would)."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    child = subprocess.Popen([sys.executable, "-c", HOLD_CLAIM, str(path)], stdout=subprocess.PIPE, text=True, env=env)
    try:
        assert child.stdout.readline().strip() == "held"
        yield child
    finally:
        child.kill()
        child.wait()


def default_sigint() -> None:
    """In a test's child process: Ctrl-C as a shell gives it (pytest's own process may hold it otherwise)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)
