"""The commands' arguments: argument types, the option blocks several commands share, and the library parameters
the parsed options give (``params_from``, ``symmetry_params``). It imports nothing numerical (the parameters'
modules import no numpy), so ``--help`` and a refused option take no time."""

from __future__ import annotations

import argparse
import functools
import math
from pathlib import Path

from ...analysis.layout import MESH_FORMATS
from ...analysis.params import MASSES, OPERATORS, PAPER_EPS, SELECTIONS, Params, parse_eps
from ...errors import ParameterError, named, require
from ...symmetry.params import MAX_SMOOTHING, SMOOTHING, SymmetryParams, default_refine_k
from .messages import for_cli

DEFAULT_OUT = Path("gisif-out")
#: The analysis options and the ``Params`` field each sets.
ANALYSIS_FIELDS = ("k", "eps", "m", "select", "mass", "operator")
#: The optional extras and the modules each one brings.
EXTRAS = {"viewer": ("polyscope", "matplotlib"), "perturb": ("pymeshlab",), "batch": ("distributed",)}


def _eps_argument(text: str) -> float | str:
    try:
        return parse_eps(text)
    except ParameterError as exc:
        raise argparse.ArgumentTypeError(for_cli(exc)) from None


#: Suffixes of the files gisif writes: an ``--out`` folder named like one is a file name given by mistake.
FILE_SUFFIXES = (".npz", ".json", ".ply", ".vtu", ".csv", ".png", ".off", ".obj", ".stl")


def folder(text: str) -> Path:
    """An argparse type: an output folder, refused when it is named like a file gisif writes (``out/a.npz``):
    the command writes several files into it.

    Examples
    --------
    >>> folder("out").name
    'out'
    >>> folder("out/star_result.npz")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: 'out/star_result.npz' is named like a file; this command writes several files \
(STEM.npz, STEM.json, ...) into a folder: pass a folder
    """
    path = Path(text)
    if path.suffix.lower() in FILE_SUFFIXES:
        raise argparse.ArgumentTypeError(f"{text!r} is named like a file; this command writes several files "
                                         "(STEM.npz, STEM.json, ...) into a folder: pass a folder")
    return path


def integer(low: int, high: int | None = None):
    """An argparse type: an integer in ``[low, high]``, refused with the range in the message.

    Examples
    --------
    >>> integer(1, 8192)("800")
    800
    >>> integer(1, 8192)("0")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: must be an integer in [1, 8192], got '0'
    """
    expected = f"an integer >= {low}" if high is None else f"an integer in [{low}, {high}]"

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            value = None
        if value is None or value < low or (high is not None and value > high):
            raise argparse.ArgumentTypeError(f"must be {expected}, got {text!r}")
        return value

    return parse


def number(low: float, high: float = float("inf"), what: str = "", open_low: bool = False):
    """An argparse type: a finite number in ``[low, high]`` (``(low, high]`` with ``open_low``).

    Examples
    --------
    >>> number(0, 1, open_low=True)("0.5")
    0.5
    >>> number(0, 1, open_low=True)("nan")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: must be a finite number in (0, 1], got 'nan'
    """
    interval = f"{'(' if open_low else '['}{low:g}, {high:g}]" if high < float("inf") else None
    expected = f"in {interval}" if interval else f"{'>' if open_low else '>='} {low:g}"
    suffix = f" ({what})" if what else ""

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            value = float("nan")
        inside = (value > low if open_low else value >= low) and value <= high
        if not (math.isfinite(value) and inside):
            raise argparse.ArgumentTypeError(f"must be a finite number {expected}{suffix}, got {text!r}")
        return value

    return parse


def command(commands, run, extra: str | None = None, threads: bool = True) -> argparse.ArgumentParser:
    """The sub-command ``NAME`` that ``run_NAME`` carries out; its docstring gives the help and the description.

    The docstring's first line (its full stop dropped, first letter lowered) is the line in ``gisif --help``,
    the paragraph after it the command's own description. Every command gets ``--quiet``, ``--json`` and
    ``--json-out``, and with ``threads`` (a command with numerical stages) ``--threads``; with ``extra`` the
    command first checks that ``gisif[extra]`` is installed.
    """
    summary, _, description = run.__doc__.partition("\n\n")
    summary = summary.strip().rstrip(".")
    parser = commands.add_parser(run.__name__.removeprefix("run_"), help=summary[0].lower() + summary[1:],
                                 description=" ".join(description.split()))
    parser.set_defaults(run=run if extra is None else _needing(extra, run), threads=None)
    parser.add_argument("--quiet", action="store_true",
                        help="print nothing on stdout and no progress (errors and warnings still go to stderr)")
    if threads:
        parser.add_argument("--threads", type=integer(1), default=None,
                            help="cores of every numerical stage (default: what each stage measured fastest with, at "
                                 "most the cores idle when it starts; batch: per worker, default 1)")
    parser.add_argument("--json", action="store_true",
                        help="print the machine-readable JSON summary on stdout instead of the text (keys: command, "
                             "shape, files, then the command's own)")
    parser.add_argument("--json-out", type=Path, default=None, metavar="FILE",
                        help="also write the JSON summary to FILE (--json=FILE is the same)")
    return parser


def _needing(extra: str, run):
    @functools.wraps(run)
    def checked(args):
        require_extra(args, extra)
        return run(args)
    return checked


def require_extra(args, extra: str, what: str | None = None) -> None:
    """Raise ``MissingExtraError`` naming ``gisif[extra]`` when one of its modules is missing."""
    for module in EXTRAS[extra]:
        require(module, extra, f"'gisif {what or args.command}'")


def add_analysis_options(parser: argparse.ArgumentParser) -> None:
    """``--k --eps --m --select --mass --operator --paper --no-cache``; defaults from ``Params()``."""
    default = Params()
    parser.add_argument("--k", type=integer(1), default=None, help=f"number of eigenpairs (default {default.k})")
    parser.add_argument("--eps", type=_eps_argument, default=None,
                        help="grouping threshold for repeated eigenvalues, in units of the Weyl mean "
                             "spacing 4*pi/area, or 'auto' to decide multiplicities from the eigenfunctions "
                             f"(their invariance; see 'gisif groups') (default {default.eps})")
    parser.add_argument("--m", type=integer(1), default=None,
                        help=f"number of non-constant GISIFs in the symmetry-factored embedding (default {default.m}; "
                             "with --select auto the number that defines the self-map and the least number used)")
    parser.add_argument("--select", choices=SELECTIONS, default=None,
                        help="GISIFs of the embedding: 'first' m non-constant ones (the paper) or "
                             "'auto': the informative ones (not nearly constant, not concentrated) whose "
                             f"invariance error under the shape's SFD self-map is below 0.5 (default {default.select})")
    parser.add_argument("--paper", action="store_true",
                        help=f"the paper's choices, --eps {PAPER_EPS} --select first (an explicit --eps or "
                             "--select still wins)")
    parser.add_argument("--mass", choices=MASSES, default=None,
                        help=f"lumped mass matrix (default {default.mass})")
    parser.add_argument("--operator", choices=tuple(OPERATORS), default=None,
                        help="Laplace-Beltrami operator: " + "; ".join(f"{name}: {about}"
                                                                      for name, about in OPERATORS.items()))
    parser.add_argument("--no-cache", action="store_true",
                        help="do not reuse or store spectra in the cache ($GISIF_CACHE_DIR, default "
                             "~/.cache/gisif/spectra)")


def add_shape_options(parser: argparse.ArgumentParser) -> None:
    """The shape argument, the analysis options, ``--as-points`` and ``--force``."""
    parser.add_argument("shape", type=Path, help="mesh or point cloud file")
    add_analysis_options(parser)
    parser.add_argument("--as-points", action="store_true",
                        help="treat a mesh file as the point cloud of its vertices")
    parser.add_argument("--force", action="store_true", help="overwrite existing output")


def add_output_options(parser: argparse.ArgumentParser, default_out: Path) -> None:
    """``--out DIR --force --format --float32 --compress``: where and how ``write_analysis`` writes."""
    parser.add_argument("--out", type=folder, default=default_out, help=f"output folder (default ./{default_out})")
    parser.add_argument("--force", action="store_true", help="overwrite existing results")
    parser.add_argument("--format", dest="formats", action="append", choices=MESH_FORMATS, default=None,
                        help="mesh file of the fields: ply (MeshLab; the first non-constant GISIF also as 'quality' "
                             "and vertex colours) or vtu (ParaView: one array per field kind, gisif and sfe, whose "
                             "components it lists); repeat for both "
                             "(default ply)")
    parser.add_argument("--float32", action="store_true",
                        help="store eigenvectors and fields in single precision (half the size; eigenvalues stay "
                             "double)")
    parser.add_argument("--compress", action="store_true", help="deflate the .npz (smaller, slower to write)")


def output_formats(args) -> dict:
    """``write_analysis`` keyword arguments from ``add_output_options``."""
    return {"formats": tuple(dict.fromkeys(args.formats or ["ply"])), "float32": args.float32,
            "compressed": args.compress}


def add_refine_option(parser: argparse.ArgumentParser) -> None:
    default = SymmetryParams.refine_k
    parser.add_argument("--refine-k", type=integer(1), default=None,
                        help=f"eigenpairs the mirror-map refinement grows to, below the vertex count (default "
                             f"{default}, or the vertex count - 1 on smaller shapes; solved together with the "
                             "analysis's, in one solve)")


def refine_k_of(args, n: int) -> int:
    """The ``--refine-k`` of a shape of ``n`` vertices: the value given, refused (``ParameterError``) unless it is
    below ``n``; without it the default, capped at ``n - 1`` (the value used is recorded in the outputs).

    Examples
    --------
    >>> refine_k_of(argparse.Namespace(refine_k=None), 150), refine_k_of(argparse.Namespace(refine_k=50), 150)
    (149, 50)
    >>> refine_k_of(argparse.Namespace(refine_k=100000), 150)
    Traceback (most recent call last):
    ...
    gisif.errors.ParameterError: refine_k = 100000 eigenpairs need refine_k < the shape's 150 vertices; pass \
refine_k <= 149
    """
    asked = getattr(args, "refine_k", None)
    if asked is None:
        return default_refine_k(n)
    if asked > n - 1:
        raise ParameterError(f"{named('refine_k')} = {asked} eigenpairs need {named('refine_k')} < the shape's "
                             f"{n} vertices; pass "
                             f"{named('refine_k')} <= {n - 1}")
    return asked


def add_smoothing_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--smoothing", type=number(0, MAX_SMOOTHING, what="a fraction of sqrt(area)"),
                        default=SMOOTHING,
                        help=f"diffusion length of the SFE before k-means, as a fraction of sqrt(area) (default "
                             f"{SMOOTHING}; 0: k-means on the plain SFE, as in the paper)")


def params_from(args) -> Params:
    """The ``Params`` the options give: ``Params()`` or ``Params.paper()`` with every option given on top."""
    base = Params.paper() if args.paper else Params()
    return base.replace(**{name: getattr(args, name) for name in ANALYSIS_FIELDS if getattr(args, name) is not None})


def symmetry_params(args, n: int | None = None) -> SymmetryParams:
    """The ``SymmetryParams`` of ``--refine-k`` (and ``--seed``, ``--max-order`` where the command has them),
    checked before any work is done; with the shape's vertex count ``n``, ``refine_k`` as ``refine_k_of`` says."""
    given = {name: getattr(args, name) for name in ("refine_k", "seed", "max_order")
             if getattr(args, name, None) is not None}
    if n is not None:
        given["refine_k"] = refine_k_of(args, n)
    return SymmetryParams(**given)
