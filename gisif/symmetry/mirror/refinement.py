"""The refinement of a mirror map: a list of steps of one signature, ``step(T, stage) -> T``, applied in order.

``REFINEMENT_STEPS`` is the list; ``Refinement`` says what a step works on (the input, the parameters, the
projection's ``kept`` and the basis span ``first`` … ``stop``). ``refine_mirror`` runs them; ``mirror_maps``
applies it to the chosen candidate and ``gisif.symmetries`` to each orientation-reversing involution it finds
(one code path for both). A new step is one module with one function of that signature and one line here
(docs/development.md shows it).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..inputs import SymmetryContext, SymmetryInput, checked_input, settings
from ..params import MirrorParams, SymmetryParams
from .involution import involution_zoomout

#: The refinement's steps, in order: each takes the map and the ``Refinement`` and returns the refined map.
REFINEMENT_STEPS = (involution_zoomout,)


@dataclass(frozen=True)
class Refinement:
    """What a refinement step works on: the input ``x``, the mirror ``params``, the ``context`` (threads,
    progress), the low eigenfunctions ``kept`` as blocks by the projection, and the basis from ``first`` to
    ``stop`` eigenfunctions."""

    x: SymmetryInput
    params: MirrorParams
    context: SymmetryContext
    kept: int
    first: int
    stop: int


def coarse_size(x: SymmetryInput, params: MirrorParams) -> int:
    """The candidates' basis: ``coarse_k`` eigenfunctions (at most ``refine_k``, at most all there are)."""
    return x.eigenpairs(min(params.coarse_k, params.refine_k)).k


def mirror_settings(params, context) -> tuple[MirrorParams, SymmetryContext]:
    """``params`` as ``MirrorParams`` (a ``SymmetryParams``'s mirror part; the defaults for None) and ``context``
    (the default for None); another type is an ``ArgumentTypeError``."""
    if isinstance(params, MirrorParams):
        return params, settings(None, context)[1]
    params, context = settings(params, context)
    return params.mirror, context


def refine_mirror(x: SymmetryInput, T: np.ndarray, params: SymmetryParams | MirrorParams | None = None,
                  context: SymmetryContext | None = None, kept: int | None = None,
                  span: tuple[int, int] | None = None) -> np.ndarray:
    """A mirror map refined by ``REFINEMENT_STEPS`` with the projection keeping ``kept`` (by default
    ``params.kept[0]``) from ``coarse_k`` to ``refine_k`` eigenfunctions (or over ``span``, the first and last
    basis size).

    Examples
    --------
    >>> import gisif
    >>> from gisif.synthetic import creature
    >>> c = creature(2)
    >>> x = gisif.analyze(c.shape, k=40, solve_k=60).symmetry_input(60)
    >>> bool(np.mean(refine_mirror(x, c.perms[1], MirrorParams(refine_k=60)) == c.perms[1]) > 0.95)
    True
    """
    x = checked_input(x)
    params, context = mirror_settings(params, context)
    first, stop = span or (coarse_size(x, params), x.eigenpairs(params.refine_k).k)
    stage = Refinement(x, params, context, params.kept[0] if kept is None else kept, first, stop)
    for step in REFINEMENT_STEPS:
        T = step(T, stage)
    return T
