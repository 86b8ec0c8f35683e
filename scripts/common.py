"""What the scripts share: where the repository and the shared shapes are, the subdivided FAUST meshes of the
large-mesh benchmarks, and the tables they write.

The scripts are grouped by what they do: ``bench/`` (timings and accuracy against peers and targets),
``checks/`` (checks of the package, the solver and the constants chosen), ``experiments/`` (the paper's claims
measured on the shared shapes), ``figures/`` (pictures); ``make_synthetic.py`` regenerates data_synthetic/.
Each script in a group puts this folder on ``sys.path`` and imports this module, so ``python
scripts/GROUP/NAME.py`` runs from anywhere; no script imports another or the tests.
"""

from __future__ import annotations

import argparse
import csv
import json
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared" / "data"
#: The large meshes of the benchmarks: FAUST 000 (5k vertices) Loop-subdivided this many times.
SIZES = {"20k": 1, "80k": 2, "320k": 3, "1.3M": 4}
#: The mesh the large ones are subdivided from.
FAUST_000 = SHARED / "meshes" / "faust_000.off"
#: A mirror map with a refined hit rate below this is a bad one (accepted as a mirror: a false accept); issue 19's
#: target under 10% noise.
GOOD_HIT_RATE = 0.90


#: The conditions of the robustness benchmarks (``perturbed``).
CONDITIONS = ("clean", "noise 5%", "noise 10%", "noise 20%", "remesh", "decimate 50%", "bridge")


def condition_slug(condition: str) -> str:
    """A condition as a file name's part.

    >>> condition_slug("noise 10%"), condition_slug("decimate 50%")
    ('noise10', 'decimate50')
    """
    return condition.replace(" ", "").replace("%", "")


def candidates_file(condition: str) -> str:
    """The mirror candidates' table of a condition (``checks/check_mirror_candidates.py``).

    >>> candidates_file("clean"), candidates_file("noise 10%")
    ('mirror_candidates.json', 'mirror_candidates_noise10.json')
    """
    return "mirror_candidates.json" if condition == "clean" else f"mirror_candidates_{condition_slug(condition)}.json"


def perturbed(shape, condition: str, seed: int):
    """The perturbed shape, its map back (nearest original vertex) and the perturbation actually applied."""
    import numpy as np

    from gisif.errors import InvalidShapeError
    from gisif.experiments import perturb

    if condition == "clean":
        return shape, np.arange(shape.n_vertices), "none"
    if condition.startswith("noise"):
        level = float(condition.split()[1].rstrip("%")) / 100
        new, back = perturb.gaussian_noise(shape, level, seed=seed)
        return new, back, f"normal noise {level:g} x mean edge, seed {seed}"
    if condition == "remesh":
        return (*perturb.remesh(shape), "isotropic remesh to the mean edge length, 10 iterations")
    if condition == "decimate 50%":
        return (*perturb.decimate(shape, 0.5), "quadric edge collapse to 50% of the faces")
    if condition == "bridge":
        try:
            return (*perturb.bridge(shape, seed=seed), "bridge (tube between two close, distant parts)")
        except InvalidShapeError:
            return (*perturb.glue(shape, seed=seed), "glue (bridge impossible: mesh too coarse there)")
    raise ValueError(condition)


def transfer_pairs(original, new, a, b):
    """Ground-truth pairs on ``new``: the same ids when the vertices are the same, else each vertex's nearest
    vertex of ``new`` to its original position; repeated pairs dropped. Also returns how far each listed vertex
    moved (Euclidean, in the original's units)."""
    import numpy as np
    from scipy.spatial import cKDTree

    if new.n_vertices == original.n_vertices and np.array_equal(new.F, original.F):
        return a, b, np.linalg.norm(new.V[np.concatenate([a, b])] - original.V[np.concatenate([a, b])], axis=1)
    distance, nearest = cKDTree(new.V).query(original.V)
    pairs = np.unique(np.column_stack([nearest[a], nearest[b]]), axis=0)
    return pairs[:, 0], pairs[:, 1], distance[np.concatenate([a, b])]


#: The TOSCA classes (a body each: an animal, a person, a non-isometric body), in the order their halves alternate.
TOSCA_CLASSES = ("cat", "centaur", "david", "dog", "horse", "michael", "noniso_gorilla", "noniso_man",
                 "noniso_woman", "victoria", "wolf")


def shape_half(stem: str) -> int:
    """The cross-validation half of a shared FAUST/TOSCA shape, by body: FAUST by subject (``faust_SSP``: subject
    ``SS``'s parity), TOSCA by class (alternating over ``TOSCA_CLASSES``), so that no subject or animal is in both.

    >>> shape_half("faust_038"), shape_half("faust_030"), shape_half("faust_045"), shape_half("tosca_cat3")
    (1, 1, 0, 0)
    """
    if stem.startswith("faust_"):
        return int(stem.removeprefix("faust_")) // 10 % 2
    body = stem.removeprefix("tosca_").rstrip("0123456789").rstrip("_")
    return TOSCA_CLASSES.index(body) % 2


def shared_shapes() -> list[Path]:
    """The shared FAUST and TOSCA meshes (../shared/data/meshes); exit with a message when absent."""
    paths = sorted(p for p in (SHARED / "meshes").glob("*.off") if p.stem.startswith(("faust", "tosca")))
    if not paths:
        raise SystemExit(f"no shared FAUST/TOSCA shapes under {SHARED / 'meshes'}")
    return paths


def experiment_parser(doc: str, out: Path) -> argparse.ArgumentParser:
    """The parser of an experiment script: its docstring's first line and ``--out`` (default ``out``)."""
    parser = argparse.ArgumentParser(description=doc.splitlines()[0])
    parser.add_argument("--out", type=Path, default=out, help=f"output folder (default {out})")
    return parser


def rotated(items: list, repeat: int) -> list:
    """``items`` started at position ``repeat`` (modulo their count): over as many repeats as items, each runs in every
    position once, so that neither the first run of a round (a colder cache) nor the machine's drift favours one.

    Examples
    --------
    >>> [rotated(["a", "b", "c"], r) for r in range(3)]
    [['a', 'b', 'c'], ['b', 'c', 'a'], ['c', 'a', 'b']]
    """
    shift = repeat % len(items) if items else 0
    return list(items[shift:]) + list(items[:shift])


def per_gisif(values) -> dict:
    """``{"gisif_1": v₁, …}``: one column per GISIF, numbered from the first non-constant one."""
    return {f"gisif_{g + 1}": float(v) for g, v in enumerate(values)}


def write_rows(rows: list[dict], out: Path, stem: str) -> None:
    """Write a table as ``OUT/STEM.csv`` and ``OUT/STEM.json`` (columns: every key, in order of appearance)."""
    out.mkdir(parents=True, exist_ok=True)
    with open(out / f"{stem}.csv", "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(dict.fromkeys(key for row in rows for key in row)))
        writer.writeheader()
        writer.writerows(rows)
    (out / f"{stem}.json").write_text(json.dumps(rows, indent=1))
    print(f"wrote {out / stem}.csv and .json")


def subdivided(size: str, source: Path = FAUST_000):
    """``(V, F)`` of ``source`` (FAUST 000) Loop-subdivided for ``size`` (a key of ``SIZES``)."""
    import igl

    from gisif.shapes.io import read_shape

    shape = read_shape(source)
    V, F = shape.V, shape.F
    for _ in range(SIZES[size]):
        V, F = igl.loop(V, F)
    return V, F


def mesh_file(size: str, work: Path, stem: str = "faust_000") -> Path:
    """The shared mesh ``stem`` (FAUST 000) subdivided for ``size`` as an OFF file in ``work``, written once."""
    path = work / f"{stem}_{size}.off"
    if not path.exists():
        from gisif.shapes.io import write_mesh
        from gisif.shapes.shape import Shape

        write_mesh(path, Shape(*subdivided(size, SHARED / "meshes" / f"{stem}.off"), name=path.stem))
    return path


def work_argument(parser: argparse.ArgumentParser) -> None:
    """``--work``: where the subdivided meshes are kept."""
    parser.add_argument("--work", type=Path, default=Path(tempfile.gettempdir()) / "gisif-end-to-end",
                        help="folder of the subdivided meshes, written once")


def mesh_arguments(parser: argparse.ArgumentParser, sizes: str) -> None:
    """``--sizes`` (comma-separated, of ``SIZES``; default ``sizes``) and ``--work`` (``work_argument``)."""
    parser.add_argument("--sizes", default=sizes, help=f"comma-separated, of {','.join(SIZES)} (default {sizes})")
    work_argument(parser)


def subdivided_operators(args):
    """``(size, L, mass)`` for each of ``args.sizes``: the Laplace–Beltrami operator of FAUST 000 subdivided."""
    from gisif.shapes.io import read_shape
    from gisif.spectral.operators import laplace_beltrami

    args.work.mkdir(parents=True, exist_ok=True)
    for size in args.sizes.split(","):
        yield (size, *laplace_beltrami(read_shape(mesh_file(size, args.work))))
