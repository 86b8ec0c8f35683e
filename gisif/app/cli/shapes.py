"""``gisif perturb`` and ``synth``: perturbed copies of a mesh and synthetic shapes with known symmetry."""

from __future__ import annotations

from pathlib import Path

from ...errors import ParameterError
from ...files import staged
from ...synthetic import SHAPE_NAMES
from .arguments import command, integer, number, require_extra
from .outputs import claim_outputs, finish, say

#: Most points ``perturb --points`` samples, and most vertices ``synth`` builds.
MAX_POINTS = MAX_SYNTH_VERTICES = 10_000_000


def register(commands) -> None:
    p = command(commands, run_perturb, threads=False)
    p.add_argument("shape", type=Path, help="mesh file")
    how = p.add_mutually_exclusive_group(required=True)
    how.add_argument("--noise", type=number(0, 10, "a fraction of the mean edge length"),
                     help="Gaussian noise, std as a fraction of the mean edge length")
    how.add_argument("--remesh", action="store_true", help="isotropic remeshing at the mean edge length")
    how.add_argument("--decimate", type=number(0, 1, open_low=True), metavar="F",
                     help="quadric decimation to fraction F of the faces")
    how.add_argument("--points", type=integer(4, MAX_POINTS), metavar="N",
                     help="sample N points uniformly by area (a cloud, .ply)")
    how.add_argument("--glue", action="store_true",
                     help="topological noise: bring the closest geodesically distant parts into contact and "
                          "fuse them (alpha wrap)")
    how.add_argument("--bridge", action="store_true",
                     help="topological noise without moving the surface: join the closest geodesically distant "
                          "parts by a thin tube (genus + 1)")
    p.add_argument("--direction", choices=["normal", "isotropic"], default="normal",
                   help="noise along the normals (default) or in 3-D")
    p.add_argument("--seed", type=integer(0), default=0,
                   help="random seed of the noise, sampling or glued parts (default 0)")
    p.add_argument("--out", type=Path, required=True, help="output mesh (.off, .obj, .ply)")
    p.add_argument("--force", action="store_true", help="overwrite existing files")

    p = command(commands, run_synth, threads=False)
    p.add_argument("name", choices=sorted(SHAPE_NAMES), help="which shape")
    p.add_argument("--resolution", type=integer(1), default=None,
                   help="tessellation resolution (each shape's default when omitted)")
    p.add_argument("--remeshed", action="store_true",
                   help="isotropic remeshing (pymeshlab): same surface, non-symmetric tessellation; "
                        "the sidecar then holds nearest-vertex maps")
    p.add_argument("--points", action="store_true", help="write the vertices as a point cloud (.ply)")
    p.add_argument("--out", type=Path, required=True, help="output mesh file (.off, .obj or .ply)")
    p.add_argument("--force", action="store_true", help="overwrite existing files")


def _perturbed(shape, args):
    from ...experiments import perturb

    if args.noise is not None:
        return perturb.gaussian_noise(shape, args.noise, args.seed, args.direction)
    if args.remesh:
        return perturb.remesh(shape)
    if args.decimate is not None:
        return perturb.decimate(shape, args.decimate)
    if args.glue:
        return perturb.glue(shape, seed=args.seed)
    if args.bridge:
        return perturb.bridge(shape, seed=args.seed)
    return perturb.sample_points(shape, args.points, args.seed)


def run_perturb(args) -> None:
    """Noise, remeshing, decimation, point sampling or gluing of a mesh.

    Write a perturbed copy of a mesh and FILE.map.npz with 'back': for each new vertex the id of its original
    vertex (identity for noise, nearest original vertex otherwise). Seeded.
    """
    if not (args.noise is not None or args.points):
        require_extra(args, "perturb", f"perturb {_how(args)}")
    map_path = args.out.with_name(args.out.name + ".map.npz")
    claim_outputs(args, [args.out, map_path])
    from ...npz import write_npz
    from ...shapes.io import check_mesh_path, read_shape, write_mesh

    check_mesh_path(args.out, bool(args.points))
    shape = read_shape(args.shape)
    if shape.is_point_cloud:
        raise ParameterError(f"{args.shape}: perturb needs a mesh")
    new, back = _perturbed(shape, args)
    with staged([args.out, map_path]) as (mesh_file, map_file):
        write_mesh(mesh_file, new, atomic=False)
        write_npz(map_file, {"back": back}, atomic=False)
    say(args, f"wrote {args.out} ({new.n_vertices} vertices) and {map_path}")
    finish(args, [args.out, map_path], vertices=new.n_vertices)


def _how(args) -> str:
    """The perturbation option given (``--remesh``, ``--decimate``, ...)."""
    return next(f"--{name}" for name in ("remesh", "decimate", "glue", "bridge") if getattr(args, name))


def synth_vertices(name: str, resolution: int) -> int:
    """About how many vertices ``gisif synth NAME --resolution R`` makes (the sphere's 10·4^R + 2, else ∝ R²).

    Examples
    --------
    >>> synth_vertices("sphere", 5)
    10242
    """
    import inspect

    from ...synthetic import SHAPES

    if name == "sphere":
        return 10 * 4 ** min(resolution, 64) + 2  # beyond any limit already, and no huge power is computed
    default = inspect.signature(SHAPES[name]).parameters["resolution"].default
    return int(SHAPES[name]().shape.n_vertices * (min(resolution, 2**32) / default) ** 2)


def check_resolution(name: str, resolution: int) -> None:
    """Refuse a resolution that would make more than ``MAX_SYNTH_VERTICES`` vertices, before building it."""
    vertices = synth_vertices(name, resolution)
    if vertices > MAX_SYNTH_VERTICES:
        raise ParameterError(f"--resolution {resolution} would make about {vertices:.2g} vertices for {name}, "
                             f"more than {MAX_SYNTH_VERTICES:.0e}; pass a smaller --resolution")


def run_synth(args) -> None:
    """Write a synthetic shape with its exact symmetry group.

    Write a synthetic shape and the sidecar FILE.symmetry.npz with its symmetry group: perms (|G|, n) vertex
    permutations, matrices (|G|, 3, 3) and names of the elements.
    """
    if args.remeshed:
        require_extra(args, "perturb", "synth --remeshed")
    sidecar = claim_outputs(args, [args.out, args.out.with_name(args.out.name + ".symmetry.npz")])[1]
    from ...shapes.io import check_mesh_path
    from ...synthetic import SHAPES, as_point_cloud, remeshed, write_symmetric_shape

    make = SHAPES[args.name]
    if args.resolution is not None:
        check_resolution(args.name, args.resolution)
    check_mesh_path(args.out, args.points)
    symmetric = make() if args.resolution is None else make(resolution=args.resolution)
    if args.remeshed:
        symmetric = remeshed(symmetric)
    if args.points:
        symmetric = as_point_cloud(symmetric)
    write_symmetric_shape(args.out, symmetric)
    kind = "exact" if symmetric.exact else "nearest-vertex"
    say(args, f"wrote {args.out} ({symmetric.shape.n_vertices} vertices) and {sidecar} "
              f"({symmetric.order} {kind} symmetries)")
    finish(args, [args.out, sidecar], name=args.name, vertices=symmetric.shape.n_vertices,
           symmetries=symmetric.order, exact=symmetric.exact)
