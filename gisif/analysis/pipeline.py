"""The main job: shape → (L, S) → spectrum → groups → GISIFs → SFE.

``analyze`` chains the pure stage functions and records what produced the
result and how long each stage took; ``regroup`` reuses a spectrum with other
grouping and selection parameters; ``prepare`` makes a shape analyzable
(repair, connected components). ``gisif.analysis.saved`` writes and reads results.
"""

from __future__ import annotations

import numbers
import time
import warnings
from collections.abc import Callable

import numpy as np

from ..checks import choice, instance, integer
from ..errors import GisifWarning, InvalidShapeError, ParameterError, SolverError, Text, named, template_of
from ..invariants.descriptors import gisifs
from ..invariants.embedding import select_sfe_columns, sfe
from ..invariants.groups import complete_groups, group_eigenvalues, weyl_spacing
from ..invariants.multiplicity import MAX_GAP, auto_groups, coarse_self_map
from ..invariants.selection import stable_columns
from ..shapes.shape import Shape, as_shape, scale_exponent, unit_scaled
from ..shapes.topology import mesh_components
from ..shapes.validation import REPAIR, check_analyzable, validate
from ..spectral.cache import SpectrumCache, cached_eigenpairs, spectrum_key
from ..spectral.operators import default_operator, laplace_beltrami
from ..spectral.spectrum import Spectrum, check_memory
from .params import AUTO, COMPONENT_POLICIES, DEFAULT_K, Params
from .result import Analysis

#: The advice in place of ``REPAIR`` for what is left after a repair.
UNREPAIRABLE = "the repair could not fix it; edit these faces in a mesh editor"


def shared_self_map(extended: Spectrum, V: np.ndarray, params: Params) -> tuple[np.ndarray, np.ndarray] | None:
    """The SFD self-map that ``eps="auto"`` and ``select="auto"`` both test invariance against, computed once
    (``gisif.invariants.multiplicity.coarse_self_map``; None when neither is asked for, or no coarse GISIF varies)."""
    return coarse_self_map(extended, V) if AUTO in (params.eps, params.select) else None


def choose_groups(spectrum: Spectrum, V: np.ndarray, eps: float | str, k: int,
                  self_map: tuple[np.ndarray, np.ndarray] | None = None,
                  following: float | None = None) -> tuple[np.ndarray, list]:
    """Groups of the first ``k`` eigenpairs and their evidence, from a spectrum with at least one more pair or
    from ``k`` pairs and the ``following`` eigenvalue (a saved analysis keeps no more: ``regroup``).

    ``eps="auto"`` decides from the eigenfunctions (``gisif.invariants.multiplicity.auto_groups``, against
    ``self_map`` where given); a number is the paper's fixed threshold in Weyl units. A group that the k-th
    eigenpair would cut is left out; with only ``following`` to tell, under ``eps="auto"`` the last group is left
    out where that eigenvalue is close enough (``MAX_GAP``) that it might have belonged to it.
    """
    if eps == AUTO:
        groups, evidence = auto_groups(spectrum, V, self_map)
        if following is not None and spectrum.k == k and \
                (following - spectrum.eigenvalues[-1]) / weyl_spacing(spectrum.area) <= MAX_GAP:
            groups, evidence = groups[:-1], evidence[:-1]
    else:
        values = spectrum.eigenvalues if following is None else np.append(spectrum.eigenvalues, following)
        groups, evidence = group_eigenvalues(values, eps, spectrum.area), []
    groups = complete_groups(groups, k)  # a prefix of the groups
    if len(groups) == 0:
        raise ParameterError(f"no group of repeated eigenvalues ends within the first {named('k')} = {k} eigenpairs; "
                             f"pass a larger {named('k')}")
    return groups, evidence[:len(groups)]


def choose_columns(fields: np.ndarray, mass: np.ndarray, V: np.ndarray, m: int, select: str,
                   evidence: list, self_map: tuple[np.ndarray, np.ndarray] | None = None) -> tuple[np.ndarray, list]:
    """The SFE's GISIF columns: ``"first"`` m non-constant (the paper) or ``"auto"`` (``stable_columns``, against
    ``self_map`` where given).

    With ``"auto"`` each group's evidence row gets its invariance error ``sfe_error``.
    """
    if select == "first":
        return select_sfe_columns(fields, mass, m), evidence
    columns, errors = stable_columns(fields, mass, V, m, self_map)
    rows = evidence or [{} for _ in range(fields.shape[1])]
    return columns, [{**row, "sfe_error": None if np.isnan(e) else float(e)} for row, e in zip(rows, errors)]


def analyze(shape, F=None, *, name: str | None = None, params: Params | None = None,
            cache: SpectrumCache | None = None, progress: Callable[[str], None] | None = None,
            solve_k: int | None = None, threads: int = 1, **changes) -> Analysis:
    """Run the GISIF pipeline on a mesh or a point cloud.

    Parameters
    ----------
    shape : Shape or (n, 3) array_like
        The shape, or its vertex positions (with ``F``).
    F : (m, 3) array_like of int, optional
        Triangles, when ``shape`` is a vertex array; without them the vertices are a point cloud.
    name : str, optional
        The result's name (its file names in ``write_analysis``); by default the Shape's own, ``"shape"``
        for arrays.
    params : Params, optional
        The analysis parameters (``Params()`` by default: automatic multiplicities and GISIF
        selection; ``Params.paper()`` for the paper's fixed ε = 0.1 and first m GISIFs).
    cache : SpectrumCache, optional
        Reuse a spectrum computed before for the same vertices, faces and settings.
    progress : callable, optional
        Called with the name of each stage as it starts (the CLI prints them for large meshes).
    solve_k : int, optional
        Solve this many eigenpairs (capped at the vertex count − 1; never fewer than ``k`` + 1) and
        keep them as ``Analysis.extended``: a symmetry map refined on more eigenpairs than the analysis
        uses (``refine_k``) then needs no second solve. The analysis itself uses the first ``k`` + 1
        exactly as without it.
    threads : int, optional
        BLAS threads of the eigensolve (1 by default; the command line passes its ``--threads``). The result
        does not depend on it.
    **changes
        Fields of ``Params`` to change (``k``, ``eps``, ``m``, ``select``, ``mass``, ``operator``).

    Returns
    -------
    Analysis
        ``warnings`` lists what validation reported but allowed (e.g. boundaries); each is
        also issued as a ``GisifWarning``. A shape whose largest coordinate is beyond
        ``2^±20`` (``gisif.shapes.shape.SCALE_BAND``) is analyzed divided by a power of two
        (exact): its result's shape, spectrum and fields are those of the scaled shape, and
        ``spectrum.info["scale"]`` is the factor (input = scale × result coordinates;
        eigenvalues ÷ scale², mass × scale², eigenvectors ÷ scale in input units).

    Raises
    ------
    InvalidShapeError
        Listing every defect that makes the operator undefined (see ``gisif.shapes.validation.validate``);
        ``prepare`` repairs or splits such shapes.
    ParameterError
        For a parameter out of range, naming the argument.

    Examples
    --------
    >>> from gisif.synthetic import sphere
    >>> a = analyze(sphere(3).shape, params=Params.paper(k=25, m=4))  # the unit sphere's l(l+1), ×(2l+1)
    >>> a.multiplicities.tolist()
    [1, 3, 5, 7, 9]
    """
    if isinstance(F, Params):
        raise ParameterError("Params was passed where F (the faces) goes; pass params=... by keyword",
                             arguments=("params",))
    shape = as_shape(shape, F, name)
    if not (cache is None or isinstance(cache, SpectrumCache)):
        raise ParameterError(f"{named('cache')} = {cache!r} must be a SpectrumCache or None; pass "
                             f"SpectrumCache(folder)")
    if not (params is None or isinstance(params, Params)):
        raise ParameterError(f"{named('params')} = {params!r} must be a Params or None")
    params = (params or Params()).replace(**changes)
    params = params.replace(operator=params.operator or default_operator(shape))
    threads = integer(threads, "threads", low=1)
    if solve_k is not None and (isinstance(solve_k, bool) or not isinstance(solve_k, numbers.Integral) or solve_k < 1):
        raise ParameterError(f"{named('solve_k')} = {solve_k!r} must be an integer >= 1 or None")
    found = [f.message for f in check_analyzable(shape, params.k)]
    for message in found:
        warnings.warn(message, GisifWarning, stacklevel=2)
    exponent = scale_exponent(shape.V)
    shape = unit_scaled(shape)
    timings = {}
    clock = time.perf_counter()

    def lap(stage: str) -> None:
        nonlocal clock
        now = time.perf_counter()
        timings[stage] = now - clock
        clock = now

    report = progress or (lambda stage: None)
    key = spectrum_key(shape, operator=params.operator, mass=params.mass, k=params.k + 1)
    if cache is None or not cache.holds(key):
        check_memory(shape.n_vertices, params.k + 1)  # before the operators: they take long at the sizes it refuses
    report("operators")
    L, s = laplace_beltrami(shape, mass=params.mass, operator=params.operator)
    lap("operators")
    report("spectrum")
    solved = max(params.k + 1, min(solve_k or 0, shape.n_vertices - 1))
    extended = cached_eigenpairs(shape, L, s, solved, params.operator, params.mass, cache, threads)
    if exponent:
        extended = Spectrum(extended.eigenvalues, extended.eigenvectors, extended.mass,
                            {**extended.info, "scale": 2.0**exponent})
    solution, extended = extended, extended.head(params.k + 1) if solved > params.k + 1 else extended
    lap("spectrum")
    self_map = shared_self_map(extended, shape.V, params)
    groups, evidence = choose_groups(extended, shape.V, params.eps, params.k, self_map)
    spectrum = extended.head(params.k)
    lap("groups")
    fields = gisifs(spectrum.eigenvectors, groups)
    lap("gisifs")
    columns, evidence = choose_columns(fields, s, shape.V, params.m, params.select, evidence, self_map)
    embedding = sfe(fields, s, columns)
    lap("embedding")
    if not (np.isfinite(fields).all() and np.isfinite(embedding).all()):
        raise SolverError(f"{shape.name}: non-finite GISIFs; the spectrum is not usable")
    return Analysis(shape, spectrum, groups, fields, columns, embedding, params,
                    float(extended.eigenvalues[params.k]), timings, evidence, tuple(found), extended=solution)


def regroup(analysis: Analysis, params: Params | None = None, **changes) -> Analysis:
    """The same spectrum grouped and embedded with other parameters (no new eigensolve).

    Parameters
    ----------
    analysis : Analysis
    params : Params, optional
        New parameters (by default the analysis's own); ``k``, ``mass`` and ``operator``
        must stay those of the spectrum.
    **changes
        Fields of ``Params`` to change (``eps``, ``m``, ``select``).

    Only the eigenvalue after the k-th is stored, not its eigenvector; with
    ``eps="auto"`` the last group is dropped when that eigenvalue is close enough
    (``gisif.invariants.multiplicity.MAX_GAP``) that it might have belonged to it.

    Examples
    --------
    >>> from gisif.synthetic import star
    >>> a = analyze(star(1).shape, k=30)
    >>> regroup(a, eps=0.1, select="first").params.eps
    0.1
    """
    from dataclasses import replace

    instance(analysis, Analysis, "analysis", "a gisif Analysis (gisif.analyze)")
    if params is not None:
        instance(params, Params, "params", "a Params or None")
    params = (params or analysis.params).replace(**changes)
    params = params.replace(operator=params.operator or analysis.params.operator)
    solved = ("k", "mass", "operator")
    changed = [name for name in solved if getattr(params, name) != getattr(analysis.params, name)]
    if changed:
        raise ParameterError(f"regroup keeps the spectrum, so {', '.join(changed)} cannot change; call analyze "
                             f"for another {changed[0]}", arguments=tuple(changed))
    spectrum = analysis.spectrum
    self_map = shared_self_map(spectrum, analysis.shape.V, params)
    groups, evidence = choose_groups(spectrum, analysis.shape.V, params.eps, spectrum.k, self_map,
                                     analysis.next_eigenvalue)
    fields = gisifs(spectrum.eigenvectors, groups)
    columns, evidence = choose_columns(fields, spectrum.mass, analysis.shape.V, params.m, params.select, evidence,
                                       self_map)
    return replace(analysis, groups=groups, gisifs=fields, sfe_columns=columns,
                   sfe=sfe(fields, spectrum.mass, columns), params=params, evidence=evidence)


def prepare(shape: Shape, k: int = DEFAULT_K, repair: bool = False,
            components: str = "largest") -> tuple[list[Shape], list[str], dict | None]:
    """Make a shape analyzable: optionally repair it, then apply the component policy.

    Parameters
    ----------
    shape : Shape
    k : int
        Components with too few vertices for ``k`` eigenpairs are left out (and said so).
    repair : bool
        Run ``gisif.shapes.repair.repair`` first (pymeshlab).
    components : {"largest", "all"}
        A shape of several connected components has one zero eigenvalue per
        component, so each is analyzed on its own: ``"largest"`` keeps the largest
        one, ``"all"`` returns each (named ``NAME.c0``, ``NAME.c1``, … largest first).

    Returns
    -------
    shapes : list of Shape
        With ``source_ids`` into the input when anything was removed or split.
    notes : list of str
        What was done, for the user.
    repair_report : dict or None

    Examples
    --------
    >>> import numpy as np
    >>> from gisif.synthetic import sphere
    >>> s = sphere(2).shape
    >>> two = Shape(np.vstack([s.V, s.V + 3]), np.vstack([s.F, s.F + s.n_vertices]), "two")
    >>> shapes, notes, _ = prepare(two, k=10, components="all")
    >>> [x.name for x in shapes]
    ['two.c0', 'two.c1']
    """
    instance(shape, Shape, "shape", "a gisif Shape (gisif.read_shape, or gisif.Shape(V, F))")
    k = integer(k, "k", low=1)
    components = choice(components, COMPONENT_POLICIES, "components")
    notes, report = [], None
    if repair and not shape.is_point_cloud:
        from ..shapes.repair import repair as repair_mesh

        shape, report = repair_mesh(shape)
        for step in report["steps"]:
            notes.append(f"repair: {step['what']} ({step['vertices']:+d} vertices, {step['faces']:+d} faces)")
    findings = validate(shape)
    splittable = ("components", "unreferenced_vertex")
    errors = [f for f in findings if f.severity == "error" and f.code not in splittable]
    if errors:  # report with the input's own vertex ids, before any split
        messages = [Text(template_of(f.message).replace(REPAIR, UNREPAIRABLE)) if repair else f.message
                    for f in errors]
        raise InvalidShapeError(Text("\n").join(messages), findings=errors)
    if shape.is_point_cloud or not any(f.code in splittable for f in findings):
        return [shape], notes, report
    parts = mesh_components(shape)
    usable = [p for p in parts if len(p) > k + 1]
    if not usable:
        raise ParameterError(f"{shape.name}: no connected component has more than {named('k')} + 1 = {k + 1} "
                             f"vertices; pass a smaller {named('k')}")
    if len(parts) == 1:
        notes.append(f"dropped {shape.n_vertices - len(parts[0])} unreferenced vertices")
        return [shape.subset(parts[0])], notes, report
    if components == "largest":
        notes.append(Text(f"{len(parts)} connected components: kept the largest ({len(parts[0])} of "
                          f"{shape.n_vertices} vertices); pass {named('components', 'all')} to analyze each"))
        return [shape.subset(parts[0])], notes, report
    if len(usable) < len(parts):
        notes.append(f"left out {len(parts) - len(usable)} components with at most {k + 1} vertices")
    return [shape.subset(p, f"{shape.name}.c{i}") for i, p in enumerate(usable)], notes, report
