"""Synthetic shapes with exactly known symmetry groups, given as vertex permutations.

Each function returns a ``SymmetricShape``: the mesh, the group's 3×3 matrices
(identity first) and each element as a vertex permutation, checked to map
vertices onto vertices within 1e-12 of the diameter. ``remeshed`` and the point
cloud helpers turn them into realistic, non-symmetric tessellations.
"""

from pathlib import Path

from ..files import staged
from ..shapes.io import write_mesh, write_symmetry
from .point_groups import SymmetricShape
from .shapes import bird, cone, creature, cup, octopus, ribbed_cone, rounded_box, sphere, star, torus, wheel
from .variants import as_point_cloud, remeshed, sampled_point_cloud

#: Every synthetic shape by name, as ``gisif synth NAME`` knows them.
SHAPES = {f.__name__: f for f in (star, wheel, sphere, torus, rounded_box, cup, octopus, creature, bird, cone,
                                  ribbed_cone)}

#: Files in the repository's data_synthetic/ and the calls that make them.
BUNDLED = {
    "star.off": lambda: star(3),
    "sphere.off": lambda: sphere(3),
    "wheel.off": lambda: wheel(1),
    "torus.off": lambda: torus(2),
    "rounded_box.off": lambda: rounded_box(2),
    "cup.off": lambda: cup(2),
    "octopus.off": lambda: octopus(2),
    "creature.off": lambda: creature(2),
    "bird.off": lambda: bird(2),
    "cone.off": lambda: cone(1),
}


def write_symmetric_shape(path: Path, symmetric: SymmetricShape) -> Path:
    """Write the shape to ``path`` and its group to ``path`` + ``.symmetry.npz``; return the sidecar's path."""
    path = Path(path)
    sidecar = path.with_name(path.name + ".symmetry.npz")
    with staged([path, sidecar]) as (mesh_file, sidecar_file):  # the sidecar last: never beside another run's mesh
        write_mesh(mesh_file, symmetric.shape, atomic=False)
        write_symmetry(sidecar_file, symmetric.perms, symmetric.matrices, symmetric.names, atomic=False)
    return sidecar


__all__ = ["BUNDLED", "SHAPES", "SymmetricShape", "as_point_cloud", "bird", "cone", "creature", "cup", "octopus",
           "remeshed", "ribbed_cone", "rounded_box", "sampled_point_cloud", "sphere", "star", "torus", "wheel",
           "write_symmetric_shape"]
