"""``symmetries``: every intrinsic symmetry of a shape as a vertex map and a functional map, and the group they form,
found by a list of steps of one signature, ``step(run) -> None``, each working on the search (``GroupRun``).

An intrinsic symmetry ``g`` maps every eigenspace of the Laplace–Beltrami operator onto
itself by an orthogonal transformation, so its functional map is block diagonal along the
(certified complete) eigenvalue groups with orthogonal blocks. ``GROUP_STEPS``:

1. ``anchor_step`` (``gisif.symmetry.group.anchors``): vertices with large SFD orbits, whose orbit
   points are candidate images, each giving an initial map;
2. ``anchor_search_step`` (``gisif.symmetry.group.search.GroupSearch``): each candidate refined by
   block-orthogonal ZoomOut, accepted within the residual bar set by the best element, kept when new,
   composed with the others until closed;
3. ``mirror_step``: unless an exact element was found (an exactly symmetric mesh, whose candidates
   converge at once), ``gisif mirror``'s map as one more candidate (``offer_mirror``): on a nearly
   bilateral shape the anchors' maps do not always converge to the mirror, this one does;
4. ``close_step``: the elements composed again (elements dropped by a lowered bar may have hidden products);
5. ``polish_step``: every orientation-reversing involution that is not exact refined as ``gisif mirror``
   refines (``polish``).

``group_of`` (``gisif.symmetry.group.report``) then keeps a consistent group table and names it.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ...checks import instance
from ...errors import ParameterError
from ..inputs import SymmetryContext, SymmetryInput, checked_input, settings
from ..maps.fmaps import symmetry_functional_map
from ..maps.measures import map_orientation
from ..mirror import MirrorMaps, mirror_maps, refine_mirror
from ..params import MirrorParams, SymmetryParams
from .anchors import choose_anchors, initial_map
from .report import Symmetries, group_of
from .search import Element, GroupSearch
from .table import compose


@dataclass
class GroupRun:
    """What the group search's steps work on: the input, the parameters (both parts: the mirror's for the mirror
    candidate and the polish), the context, the search (its elements so far), the anchors once chosen, and
    ``gisif mirror``'s maps of the input when the caller has them."""

    x: SymmetryInput
    params: SymmetryParams
    context: SymmetryContext
    search: GroupSearch
    mirror: MirrorMaps | None = None
    anchors: list = field(default_factory=list)


def search_anchors(search: GroupSearch, anchors: list[tuple[int, np.ndarray]], context: SymmetryContext) -> None:
    """Try each anchor's candidate images in turn (skipping those a known element already sends it to) until
    ``max_misses`` in a row give no new element or ``max_order`` elements are found; close after each new one."""
    params, x = search.params, search.x
    times = np.array(params.heat_times) * x.area
    for anchor, images in anchors:  # a second anchor: its stabilizer may differ (no vertex of a coarse mesh is generic)
        context.report(f"candidates ({len(images)} SFD minima of vertex {anchor})")
        misses = 0
        for y in images:
            if len(search.elements) >= params.max_order or misses >= params.max_misses:
                break
            if any(e.map[anchor] == y for e in search.elements):
                continue  # a known element already sends the anchor there
            if search.consider(initial_map(x, anchor, int(y), times, search.workers), "anchor"):
                misses = 0
                search.close()
            else:
                misses += 1


def offer_mirror(search: GroupSearch, M: np.ndarray, accepted: bool) -> None:
    """``gisif mirror``'s map ``M`` as a candidate: it replaces the known element it matches where its residual
    is lower; a new one is kept within the bar, or above it where nothing but the identity was found and
    ``gisif mirror`` ``accepted`` it (true mirrors of bent shapes have residuals above any bar that rejects
    wrong elements of remeshed ones); otherwise it is refined like the others."""
    x, params = search.x, search.params
    residual = search.residual(M)
    element = Element(M, symmetry_functional_map(x.spectrum, x.groups, M, x.basis, params.verify_k), residual, "mirror")
    e, distance = search.nearest(M)
    if distance <= params.same_element:
        if e > 0 and residual < search.elements[e].residual:  # a better map of a known element
            search.add(element, index=e)
    elif residual <= search.threshold() or (len(search.elements) == 1 and accepted):
        search.add(Element(element.map, element.fmap, residual, "mirror", exempt=residual > search.threshold()))
    else:
        search.consider(M, "closure", start=x.basis)


def polish(search: GroupSearch, mirror: MirrorParams, context: SymmetryContext) -> None:
    """Refine every orientation-reversing involution that is not exact (nor already ``gisif mirror``'s map) as
    ``gisif mirror`` refines (``refine_mirror``); the result replaces the element where it is still nearest to
    it (within ``same_element``), still reverses the orientation and passes the residual bar."""
    x, params = search.x, search.params
    bar = search.threshold()
    identity = np.arange(x.n)
    for e, element in enumerate(list(search.elements)):
        T = element.map
        if e == 0 or element.origin == "mirror" or element.residual <= params.residual_floor \
                or map_orientation(T, x.shape.V, x.shape.F) >= 0 \
                or search.probe.distance(compose(T, T), identity) > params.same_element:
            continue
        context.report(f"mirror refinement of element {e}")
        P = refine_mirror(x, T, mirror, context)
        nearest, distance = search.nearest(P)
        residual = search.residual(P)
        if nearest == e and distance <= params.same_element and residual <= bar \
                and map_orientation(P, x.shape.V, x.shape.F) < 0:
            fmap = symmetry_functional_map(x.spectrum, x.groups, P, x.basis, params.verify_k)
            search.elements[e] = Element(P, fmap, residual, "polished")


def anchor_step(run: GroupRun) -> None:
    run.context.report("anchor")
    run.anchors = choose_anchors(run.x, run.search.params)


def anchor_search_step(run: GroupRun) -> None:
    search_anchors(run.search, run.anchors, run.context)


def mirror_step(run: GroupRun) -> None:
    search = run.search
    if len(search.elements) >= search.params.max_order or search.exact:
        return  # a dominant reflection is looked for where the anchors miss it
    run.context.report(f"mirror candidate (k = {run.params.refine_k})")
    found = run.mirror or mirror_maps(run.x, run.params.mirror, run.context)
    offer_mirror(search, found.refined, found.reports["refined"].accepted)


def close_step(run: GroupRun) -> None:
    run.search.close()


def polish_step(run: GroupRun) -> None:
    polish(run.search, run.params.mirror, run.context)


#: The group search's steps, in order.
GROUP_STEPS = (anchor_step, anchor_search_step, mirror_step, close_step, polish_step)


def symmetries(x: SymmetryInput, params: SymmetryParams | None = None, context: SymmetryContext | None = None,
               mirror: MirrorMaps | None = None) -> Symmetries:
    """Every intrinsic symmetry of a mesh, the group table and the group's name.

    Parameters
    ----------
    x : SymmetryInput
        Of a triangle mesh (the orientation test needs faces); ``gisif.Analysis.symmetry_input(refine_k)``
        makes one, with the eigenpairs the mirror refinement needs.
    params : SymmetryParams, optional
        ``max_order`` stops the search after that many elements; ``seed`` seeds the anchors, probes and
        distortion sources; ``refine_k`` the eigenpairs of the mirror refinement.
    context : SymmetryContext, optional
        Progress (the name of each stage as it starts) and threads.
    mirror : MirrorMaps, optional
        ``gisif mirror``'s maps of ``x`` with these ``params`` where the caller has them (else made here when
        the search needs them).

    Returns
    -------
    Symmetries

    Raises
    ------
    ParameterError
        If ``x`` is of a point cloud.

    Examples
    --------
    >>> import gisif
    >>> from gisif.synthetic import rounded_box
    >>> found = symmetries(gisif.analyze(rounded_box(2).shape, k=40).symmetry_input(40))
    >>> found.order, found.name
    (8, 'D2h')
    """
    x = checked_input(x)
    params, context = settings(params, context)
    if mirror is not None:
        instance(mirror, MirrorMaps, "mirror", "a MirrorMaps (gisif.mirror_maps) or None")
    if x.shape.F is None:
        raise ParameterError("symmetries needs a triangle mesh (orientation is tested on faces); "
                             "this shape is a point cloud", arguments=("x",))
    run = GroupRun(x, params, context, GroupSearch(x, params.group, context.threads()), mirror)
    for step in GROUP_STEPS:
        step(run)
    return group_of(run.search, run.anchors, context, params.to_json())
