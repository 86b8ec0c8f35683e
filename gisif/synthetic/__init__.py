"""Synthetic shapes with exactly known symmetry groups, given as vertex permutations.

Each function returns a ``SymmetricShape``: the mesh, the group's 3×3 matrices
(identity first) and each element as a vertex permutation, checked to map
vertices onto vertices within 1e-12 of the diameter. ``remeshed`` and the point
cloud helpers turn them into realistic, non-symmetric tessellations.

``SHAPE_NAMES`` is all that importing the package loads; every other name is imported from its module when first
used (PEP 562, as ``gisif`` does), so that ``gisif synth --help`` lists the shapes without loading numpy.
"""

from __future__ import annotations

import importlib
from pathlib import Path
from typing import TYPE_CHECKING

#: Every synthetic shape by name, as ``gisif synth NAME`` knows them: a function of ``gisif.synthetic.shapes`` each.
SHAPE_NAMES = ("star", "wheel", "sphere", "torus", "rounded_box", "cup", "octopus", "creature", "bird", "cone",
               "ribbed_cone")
#: The other public names and the module each is imported from.
_LAZY = {"BUNDLED": "bundled", "SymmetricShape": "point_groups", "as_point_cloud": "variants", "remeshed": "variants",
         "sampled_point_cloud": "variants", **dict.fromkeys(SHAPE_NAMES, "shapes")}

__all__ = ["BUNDLED", "SHAPES", "SHAPE_NAMES", "SymmetricShape", "as_point_cloud", "bird", "cone", "creature", "cup",
           "octopus", "remeshed", "ribbed_cone", "rounded_box", "sampled_point_cloud", "sphere", "star", "torus",
           "wheel", "write_symmetric_shape"]


def __getattr__(name: str):
    """``SHAPES`` (each shape's function by name) and the names of ``_LAZY``, imported on first use."""
    if name == "SHAPES":
        shapes = importlib.import_module(".shapes", __name__)
        value = {shape: getattr(shapes, shape) for shape in SHAPE_NAMES}
    elif name in _LAZY:
        value = getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
    else:
        raise AttributeError(f"module 'gisif.synthetic' has no attribute {name!r}")
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))


def write_symmetric_shape(path: Path, symmetric: SymmetricShape) -> Path:
    """Write the shape to ``path`` and its group to ``path`` + ``.symmetry.npz``; return the sidecar's path."""
    from ..files import staged
    from ..shapes.io import write_mesh, write_symmetry

    path = Path(path)
    sidecar = path.with_name(path.name + ".symmetry.npz")
    with staged([path, sidecar]) as (mesh_file, sidecar_file):  # the sidecar last: never beside another run's mesh
        write_mesh(mesh_file, symmetric.shape, atomic=False)
        write_symmetry(sidecar_file, symmetric.perms, symmetric.matrices, symmetric.names, atomic=False)
    return sidecar


if TYPE_CHECKING:  # what type checkers and IDEs see; at run time ``__getattr__`` imports each name
    from .bundled import BUNDLED
    from .point_groups import SymmetricShape
    from .shapes import bird, cone, creature, cup, octopus, ribbed_cone, rounded_box, sphere, star, torus, wheel
    from .variants import as_point_cloud, remeshed, sampled_point_cloud

    SHAPES: dict
