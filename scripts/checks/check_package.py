"""Check the built distributions as a user gets them (``make package``, run by CI).

Given the folder ``python -m build`` wrote (an sdist, and a wheel built from that sdist, so a file the sdist
lacks fails the build), check that the sdist holds the sources, docs and license and the wheel the package
with ``py.typed`` and the ``gisif`` command but no tests; then install the wheel alone (no extras) into a
fresh virtualenv and, from a folder outside the clone, run ``gisif --version``, ``gisif synth``,
``gisif analyze`` on the synthesized shape and on the clone's ``data_synthetic/star.off``, and read the
result back with the library. Last, run the README's install lines as written (``readme_install_lines``)
in a fresh copy of the clone's tracked files, and check that every extra's modules import there.
Exits non-zero with the reason on the first failure.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tarfile
import tempfile
import venv
import zipfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # scripts/: common.py

from common import ROOT

#: Files the sdist must hold (relative to its top folder).
SDIST_FILES = ("pyproject.toml", "README.md", "LICENSE", "gisif/__init__.py", "gisif/py.typed",
               "gisif/app/cli/__init__.py")
#: Files the wheel must hold.
WHEEL_FILES = ("gisif/__init__.py", "gisif/py.typed", "gisif/app/cli/__init__.py", "gisif/synthetic/shapes.py")


def fail(message: str) -> None:
    raise SystemExit(f"check_package: {message}")


def only(folder: Path, pattern: str) -> Path:
    found = sorted(folder.glob(pattern))
    if len(found) != 1:
        fail(f"expected one {pattern} in {folder}, found {[p.name for p in found]}")
    return found[0]


def check_sdist(path: Path) -> None:
    with tarfile.open(path) as archive:
        names = {name.split("/", 1)[1] for name in archive.getnames() if "/" in name}
    missing = [name for name in SDIST_FILES if name not in names]
    if missing:
        fail(f"{path.name} lacks {missing}")


def check_wheel(path: Path) -> None:
    with zipfile.ZipFile(path) as archive:
        names = set(archive.namelist())
        entry_points = next((archive.read(n).decode() for n in names if n.endswith(".dist-info/entry_points.txt")), "")
    missing = [name for name in WHEEL_FILES if name not in names]
    if missing:
        fail(f"{path.name} lacks {missing}")
    if any(name.startswith(("tests/", "scripts/", "data_synthetic/")) for name in names):
        fail(f"{path.name} holds the tests, scripts or data of the clone")
    if "gisif = gisif.app.cli:main" not in entry_points:
        fail(f"{path.name} does not install the gisif command")


def run(argv: list, cwd: Path) -> str:
    print("$", " ".join(map(str, argv)), flush=True)
    env = {**os.environ, "GISIF_CACHE_DIR": str(cwd / "cache")}  # not the user's cache
    done = subprocess.run([str(a) for a in argv], cwd=cwd, capture_output=True, text=True, env=env)
    if done.returncode != 0:
        fail(f"{' '.join(map(str, argv))} exited with {done.returncode}:\n{done.stdout}{done.stderr}")
    return done.stdout


def check_install(wheel: Path, work: Path) -> None:
    """Install ``wheel`` into a fresh virtualenv under ``work`` and use it from there."""
    env = work / "venv"
    venv.EnvBuilder(with_pip=True).create(env)
    python, gisif = env / "bin" / "python", env / "bin" / "gisif"
    run([python, "-m", "pip", "install", "--quiet", wheel], work)
    version = run([gisif, "--version"], work).split()[-1]
    run([gisif, "synth", "star", "--resolution", "1", "--out", work / "star.off"], work)
    run([gisif, "analyze", work / "star.off", "--k", "30", "--out", work / "out"], work)
    run([gisif, "analyze", ROOT / "data_synthetic" / "star.off", "--k", "30", "--out", work / "clone"], work)
    summary = json.loads((work / "clone" / "star.json").read_text())
    if summary["versions"]["gisif"] != version:
        fail(f"the result records gisif {summary['versions']['gisif']}, the command says {version}")
    probe = ("import gisif, pathlib; a = gisif.read_analysis('out/star.npz'); "
             "print(pathlib.Path(gisif.__file__).parent, a.shape.n_vertices)")
    where, vertices = run([python, "-c", probe], work).split()
    if not Path(where).is_relative_to(env):
        fail(f"gisif was imported from {where}, not from the fresh virtualenv")
    if not (Path(where) / "py.typed").is_file():
        fail("the installed package has no py.typed")
    print(f"ok: gisif {version} from {wheel.name}: analyzed {vertices} vertices in a fresh virtualenv")


def readme_install_lines(readme: str) -> list[str]:
    """The commands of the first ``sh`` block under the README's ``## Install`` heading, comments dropped."""
    section = readme.split("\n## Install\n", 1)[1].split("\n## ", 1)[0]
    block = section.split("```sh\n", 1)[1].split("```", 1)[0]
    return [re.sub(r"\s+#.*$", "", line).strip() for line in block.splitlines() if line.strip()]


def check_readme_install(work: Path) -> None:
    """Run the README's install lines in ``work``, where ``work/gisif`` is a copy of the clone's tracked files."""
    tracked = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, capture_output=True, text=True, check=True)
    for name in filter(None, tracked.stdout.split("\0")):
        (work / "gisif" / name).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(ROOT / name, work / "gisif" / name)
    lines = readme_install_lines((ROOT / "README.md").read_text())
    probe = "python -c 'import gisif, polyscope, matplotlib, pymeshlab, distributed'"
    run(["bash", "-euo", "pipefail", "-c", "\n".join([*lines, "gisif --version", probe])], work)
    print(f"ok: the README's {len(lines)} install lines ran as written in a fresh copy of the clone")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("dist", type=Path, help="the folder python -m build wrote")
    args = parser.parse_args()
    sdist, wheel = only(args.dist, "gisif-*.tar.gz"), only(args.dist, "gisif-*.whl")
    check_sdist(sdist)
    check_wheel(wheel)
    with tempfile.TemporaryDirectory(prefix="gisif-package-") as work:
        check_install(wheel.resolve(), Path(work))
    with tempfile.TemporaryDirectory(prefix="gisif-readme-") as work:
        check_readme_install(Path(work))


if __name__ == "__main__":
    sys.exit(main())
