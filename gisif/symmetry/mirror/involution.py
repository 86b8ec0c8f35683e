"""The mirror refinement's ZoomOut step: functional maps projected onto orthogonal involutions, block by block along
the low eigenvalue groups (``mirror_projection``), on a growing basis (``linear_schedule``)."""

from __future__ import annotations

import numpy as np

from ...invariants.selfmap import sample_vertices
from ..inputs import SymmetryInput
from ..maps.fmaps import blockwise, group_blocks, nearest_involution
from ..maps.zoomout import Projection, full_map, zoomout


def mirror_projection(x: SymmetryInput, kept: int) -> Projection:
    """The refinement's projection: the nearest orthogonal involution, block by block along the eigenvalue
    groups that end within the first ``kept`` eigenfunctions (the low ones, whose eigenspaces a reflection
    keeps), one block beyond (where a near symmetry mixes close eigenvalues)."""
    def project(C: np.ndarray) -> np.ndarray:
        return blockwise(C, group_blocks(x.groups, len(C), kept), nearest_involution)

    return project


def linear_schedule(start: int, stop: int, step: int) -> list[int]:
    """Basis sizes ``start, start + step, …`` up to ``stop`` (which ends it).

    Examples
    --------
    >>> linear_schedule(7, 20, 4)
    [7, 11, 15, 19, 20]
    """
    return list(range(start, stop, step)) + [stop]


def involution_zoomout(T: np.ndarray, stage) -> np.ndarray:
    """A refinement step (``gisif.symmetry.mirror.refinement``): ZoomOut among involutions (``mirror_projection``
    keeping ``stage.kept``) from ``stage.first`` to ``stage.stop`` eigenfunctions, ``fine_step`` more per
    iteration, on ``fine_sample`` seeded vertices; every vertex mapped at the end."""
    x, params = stage.x, stage.params
    spectrum, workers = x.eigenpairs(stage.stop), stage.context.threads()
    ids = sample_vertices(spectrum.mass, params.fine_sample, params.seed)
    schedule = linear_schedule(stage.first, stage.stop, params.fine_step)
    _, C = zoomout(spectrum, T, schedule, mirror_projection(x, stage.kept), ids, workers)
    return full_map(spectrum, C, workers)
