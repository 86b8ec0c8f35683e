"""The parameters of the symmetry tools: one small frozen value per pipeline (``MirrorParams`` for the mirror
search, ``GroupParams`` for the group search) and ``SymmetryParams``, the flat value a user sets and a result
records, which holds both (``SymmetryParams.mirror``, ``SymmetryParams.group``). Nothing numerical is imported
(the command line's option tables read the defaults here).

Each field's lower bound is written beside it (``bounded``), so a new parameter is one line; ``check_fields``
validates every field by its type and bound. Which shapes each default was chosen on is in
docs/experiments/symmetry_generalization.md (mirror maps) and docs/experiments/symmetries.md (the group search).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

from ..checks import instance, integer, number, replaced
from ..errors import ParameterError, named

#: Diffusion length of the SFE before the segmentation's k-means, as a fraction of √area
#: (``gisif.symmetry.applications.segmentation.segment_analysis``).
SMOOTHING = 0.05
#: Largest diffusion length, as a fraction of √area: one as long as the shape itself already makes the SFE constant.
MAX_SMOOTHING = 1.0


def bounded(default, low, strict: bool = False):
    """A dataclass field with default ``default`` whose value must be at least ``low`` (above it when ``strict``)."""
    return field(default=default, metadata={"low": low, "strict": strict})


def check_fields(params) -> None:
    """Check every field of the frozen dataclass ``params`` by its annotation and bound (``bounded``), storing the
    checked value: ``int`` an integer, ``float`` a finite number, ``tuple`` a tuple of such numbers (each within the
    bound); otherwise a ``ParameterError`` or ``ArgumentTypeError`` naming the field."""
    for f in dataclasses.fields(params):
        low, strict = f.metadata.get("low"), f.metadata.get("strict", False)
        value = getattr(params, f.name)
        if f.type == "int":
            value = integer(value, f.name, low=low)
        elif f.type == "float":
            value = number(value, f.name, low=low, strict=strict)
        elif f.type == "tuple":
            items = instance(value, (tuple, list), f.name, "a tuple of numbers")
            value = tuple(number(v, f.name, low=low, strict=strict) if isinstance(f.default[0], float)
                          else integer(v, f.name, low=low) for v in items)
            if not value:
                raise ParameterError(f"{named(f.name)} must hold at least one value")
        object.__setattr__(params, f.name, value)


@dataclass(frozen=True)
class MirrorParams:
    """The mirror search's parameters (``gisif.symmetry.mirror``).

    Parameters
    ----------
    refine_k : int
        Eigenpairs the refinement grows its basis to (``gisif mirror --refine-k``).
    signs : int
        Low eigenfunctions whose sign patterns give the candidate starts (``gisif.symmetry.maps.signs``).
    kept : tuple of int
        The refinement keeps the eigenvalue groups within this many low eigenfunctions as blocks of its
        functional maps; one search per value, the map of least ``mirror_energy`` kept.
    candidates : int
        Sign patterns tried (the most plausible, ``plausible_patterns``), besides the SFD map.
    coarse_k, coarse_step, sample : int
        The candidates are refined to ``coarse_k`` eigenfunctions, ``coarse_step`` more per iteration, on an
        area-weighted sample of ``sample`` vertices, before the best is chosen.
    fine_step, fine_sample : int
        The chosen one is refined on from ``coarse_k`` to ``refine_k``, ``fine_step`` more per iteration, on
        ``fine_sample`` vertices; every vertex is mapped once at the end.
    sources : int
        Geodesic sources of the distortions.
    max_fixed, fixed_band : float
        Largest area fraction an accepted mirror moves by less than ``fixed_band``·√area.
    max_orientation : float
        Largest orientation (``gisif.symmetry.maps.measures.map_orientation``: −1 reverses it everywhere) of an
        accepted mirror: −0.75, at least 7/8 of the area reversed (where it was chosen:
        docs/experiments/implementation_choices.md).
    seed : int
        Seeds the vertex samples and the distortion's sources.

    Examples
    --------
    >>> MirrorParams(refine_k=4)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    gisif.errors.ParameterError: refine_k = 4 must be at least 8 (the refinement starts from ...); pass a ...
    """

    refine_k: int = bounded(200, 1)
    signs: int = bounded(6, 1)
    kept: tuple = bounded((7, 15), 1)
    candidates: int = bounded(8, 1)
    coarse_k: int = bounded(40, 1)
    coarse_step: int = bounded(2, 1)
    sample: int = bounded(1000, 1)
    fine_step: int = bounded(8, 1)
    fine_sample: int = bounded(2500, 1)
    sources: int = bounded(8, 1)
    max_fixed: float = bounded(0.3, 0)
    fixed_band: float = bounded(0.05, 0)
    max_orientation: float = bounded(-0.75, -1.0)
    seed: int = bounded(0, 0)

    def __post_init__(self):
        check_fields(self)
        for name in ("refine_k", "coarse_k"):
            if getattr(self, name) < self.signs + 2:
                raise ParameterError(f"{named(name)} = {getattr(self, name)} must be at least {self.signs + 2} "
                                     f"(the refinement starts from signs + 1 = {self.signs + 1} eigenfunctions); "
                                     f"pass a larger {named(name)}")


@dataclass(frozen=True)
class GroupParams:
    """The group search's parameters (``gisif.symmetry.group``).

    Parameters
    ----------
    max_order : int
        Largest group looked for (``gisif symmetries --max-order``).
    anchors, anchor_candidates, orbit_candidates, max_misses : int
        The search tries the candidate images of the best ``anchors`` of ``anchor_candidates`` seeded vertices
        (their orbits' gaps looked for among ``orbit_candidates`` SFD minima) until ``max_misses`` in a row give
        no new element.
    heat_times : tuple of float
        Heat kernel times (units of the area) of the initial maps.
    search_sample, search_coarse, search_final : int
        The search refines on ``search_sample`` vertices, on the whole basis (``search_final`` iterations at
        most) and, where that fails, again from ``search_coarse`` eigenfunctions upwards.
    search_growth : float
        Growth of the basis per iteration (at group boundaries).
    verify_k : int
        Eigenfunctions up to which the functional maps are block orthogonal along the groups.
    residual_ratio, residual_floor, max_residual : float
        An element is accepted when its eigenspace residual is at most ``residual_ratio`` times the best
        non-identity element's, or at most ``residual_floor``, and never above ``max_residual``.
    probe_time, probe_sample, same_element : float, int, float
        Two maps are the same element when the images of ``probe_sample`` vertices lie within ``same_element``
        (relative to random pairs) in diffusion coordinates of time ``probe_time``·area; a composition farther
        than twice that from every element matches none.
    sources : int
        Geodesic sources of the elements' distortions.
    seed : int
        Seeds the vertex samples, the anchors and the distortion's sources.
    """

    max_order: int = bounded(120, 1)
    anchors: int = bounded(2, 1)
    anchor_candidates: int = bounded(16, 1)
    orbit_candidates: int = bounded(256, 1)
    max_misses: int = bounded(10, 1)
    heat_times: tuple = bounded((0.005, 0.02, 0.08), 0, strict=True)
    search_sample: int = bounded(1000, 1)
    search_coarse: int = bounded(8, 1)
    search_final: int = bounded(3, 1)
    search_growth: float = bounded(1.4, 1.0, strict=True)
    verify_k: int = bounded(30, 1)
    residual_ratio: float = bounded(4.0, 0)
    residual_floor: float = bounded(1e-6, 0)
    max_residual: float = bounded(0.3, 0)
    probe_time: float = bounded(0.002, 0)
    probe_sample: int = bounded(100, 1)
    same_element: float = bounded(0.25, 0)
    sources: int = bounded(8, 1)
    seed: int = bounded(0, 0)

    def __post_init__(self):
        check_fields(self)


class _SymmetryParamsMethods:
    """What ``SymmetryParams`` does besides holding the fields (its fields are made from the two parts)."""

    def __post_init__(self):
        for part in (self.mirror, self.group):  # each part checks its fields; the checked values are kept
            for f in dataclasses.fields(part):
                object.__setattr__(self, f.name, getattr(part, f.name))

    @property
    def mirror(self) -> MirrorParams:
        """The mirror search's part."""
        return part_of(self, MirrorParams)

    @property
    def group(self) -> GroupParams:
        """The group search's part."""
        return part_of(self, GroupParams)

    def replace(self, **changes) -> SymmetryParams:
        """A copy with some fields changed (validated again)."""
        return replaced(self, changes, "symmetry")

    def to_json(self) -> dict:
        """The fields as a JSON-ready dict."""
        return {**dataclasses.asdict(self), "heat_times": list(self.heat_times), "kept": list(self.kept)}


def joined_fields(*parts: type) -> list[tuple]:
    """The fields of ``parts`` in order, each name once, ``seed`` last (as ``make_dataclass`` takes them)."""
    found = {}
    for part in parts:
        for f in dataclasses.fields(part):
            found.setdefault(f.name, (f.name, f.type, field(default=f.default, metadata=f.metadata)))
    return [row for name, row in found.items() if name != "seed"] + [found["seed"]]


SymmetryParams = dataclasses.make_dataclass("SymmetryParams", joined_fields(MirrorParams, GroupParams),
                                            bases=(_SymmetryParamsMethods,), frozen=True)
SymmetryParams.__module__ = __name__
SymmetryParams.__doc__ = """The parameters of mirror maps and of the symmetry group search, as a user sets them and a
result records them: the fields of ``MirrorParams`` and of ``GroupParams`` in one frozen value (``sources`` and
``seed`` shared; see those classes for each field). ``mirror`` and ``group`` give each pipeline its own part.

Examples
--------
>>> SymmetryParams().replace(refine_k=120).refine_k
120
>>> SymmetryParams(refine_k=120).mirror.refine_k, SymmetryParams(max_order=4).group.max_order
(120, 4)
>>> SymmetryParams(refine_k=4)  # doctest: +ELLIPSIS
Traceback (most recent call last):
...
gisif.errors.ParameterError: refine_k = 4 must be at least 8 (the refinement starts from ...); pass a ...
"""


def part_of(params: SymmetryParams, kind: type):
    """The ``kind`` (``MirrorParams`` or ``GroupParams``) made of the matching fields of ``params``."""
    return kind(**{f.name: getattr(params, f.name) for f in dataclasses.fields(kind)})


def default_refine_k(n: int) -> int:
    """The refinement's eigenpairs on a shape of ``n`` vertices by default: ``SymmetryParams.refine_k``, at most
    ``n - 1`` (the command line's default ``--refine-k`` and ``Analysis.symmetry_params``).

    Examples
    --------
    >>> default_refine_k(5000), default_refine_k(150)
    (200, 149)
    """
    return min(SymmetryParams.refine_k, n - 1)
