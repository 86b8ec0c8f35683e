"""The main job: shape → (L, S) → spectrum → groups → GISIFs → SFE, and its files.

``analyze`` chains the pure stage functions and records what produced the
result and how long each stage took; ``write_analysis`` saves it as
``STEM.npz``, ``STEM.ply`` and ``STEM.json``.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..version import __version__
from ..spectral.cache import SpectrumCache, cached_eigenpairs
from ..invariants.descriptors import gisifs
from ..invariants.embedding import DEFAULT_M, SELECTIONS, select_sfe_columns, sfe, stable_columns
from ..errors import InvalidShapeError, ParameterError, SolverError
from ..invariants.groups import AUTO, DEFAULT_EPS, complete_groups, group_eigenvalues, group_means, multiplicities, parse_eps
from ..shapes.io import atomic_paths, refuse_existing, to_json, write_npz, write_ply
from ..spectral.operators import default_operator, laplace_beltrami
from ..shapes.shape import Shape, check_analyzable, mesh_components, validate
from ..spectral.spectrum import Spectrum

COMPONENT_POLICIES = ("largest", "all")

DEFAULT_K = 100


@dataclass(frozen=True, eq=False)
class Analysis:
    """Everything ``analyze`` computed for one shape.

    Attributes
    ----------
    shape : Shape
    spectrum : Spectrum
        The first ``k`` eigenpairs.
    groups : (g, 2) int array
        Complete groups of repeated eigenvalues, half-open ranges into the spectrum.
    gisifs : (n, g) float array
        One GISIF per group (the first is the constant of λ₀ = 0).
    sfe_columns : (m,) int array
        Which GISIFs make up the SFE.
    sfe : (n, m) float array
        Symmetry-factored embedding.
    params : dict
        The parameters and package version that produced the result.
    timings : dict
        Seconds per stage.
    evidence : list of dict
        Per group, why it was formed (``--eps auto``: gaps, invariance, confidence;
        see ``gisif.invariants.multiplicity``) and, with ``--select auto``, its invariance error
        ``sfe_error``; empty for the paper's fixed ε and first-m choice.
    """

    shape: Shape
    spectrum: Spectrum
    groups: np.ndarray
    gisifs: np.ndarray
    sfe_columns: np.ndarray
    sfe: np.ndarray
    params: dict = field(default_factory=dict)
    timings: dict = field(default_factory=dict)
    evidence: list = field(default_factory=list)

    @property
    def group_values(self) -> np.ndarray:
        """Mean eigenvalue of each group."""
        return group_means(self.spectrum.eigenvalues, self.groups)

    @property
    def multiplicities(self) -> np.ndarray:
        """Number of eigenvalues in each group."""
        return multiplicities(self.groups)

    def group_table(self) -> list[dict]:
        """One row per group: index, range, mean eigenvalue, multiplicity, whether in the SFE, and its evidence."""
        in_sfe = set(self.sfe_columns.tolist())
        evidence = self.evidence or [{}] * len(self.groups)
        return [
            {"group": i, "start": int(a), "stop": int(b), "eigenvalue": float(v), "multiplicity": int(b - a),
             "in_sfe": i in in_sfe, **extra}
            for i, ((a, b), v, extra) in enumerate(zip(self.groups, self.group_values, evidence))
        ]


def choose_groups(extended: Spectrum, V: np.ndarray, eps: float | str, k: int) -> tuple[np.ndarray, list]:
    """Groups of the first ``k`` eigenpairs, from a spectrum with at least one more, and their evidence.

    ``eps="auto"`` decides from the eigenfunctions (``gisif.invariants.multiplicity.auto_groups``);
    a number is the paper's fixed threshold in Weyl units. A group that the k-th
    eigenpair would cut is left out.
    """
    eps = parse_eps(eps)
    if eps == AUTO:
        from ..invariants.multiplicity import auto_groups

        groups, evidence = auto_groups(extended, V)
    else:
        groups, evidence = group_eigenvalues(extended.eigenvalues, eps, extended.area), []
    groups = complete_groups(groups, k)  # a prefix of the groups
    return groups, evidence[:len(groups)]


def choose_columns(fields: np.ndarray, mass: np.ndarray, V: np.ndarray, m: int, select: str,
                   evidence: list) -> tuple[np.ndarray, list]:
    """The SFE's GISIF columns: ``"first"`` m non-constant (the paper) or ``"auto"`` (``stable_columns``).

    With ``"auto"`` each group's evidence row gets its invariance error ``sfe_error``.
    """
    if select not in SELECTIONS:
        raise ParameterError(f"unknown GISIF selection '{select}'; use one of {', '.join(SELECTIONS)}")
    if select == "first":
        return select_sfe_columns(fields, mass, m), evidence
    columns, errors = stable_columns(fields, mass, V, m)
    rows = evidence or [{} for _ in range(fields.shape[1])]
    return columns, [{**row, "sfe_error": None if np.isnan(e) else float(e)} for row, e in zip(rows, errors)]


def analyze(shape: Shape, k: int = DEFAULT_K, eps: float | str = DEFAULT_EPS, m: int = DEFAULT_M,
            mass: str = "voronoi", operator: str | None = None, cache: SpectrumCache | None = None,
            progress: Callable[[str], None] | None = None, select: str = "first") -> Analysis:
    """Run the GISIF pipeline on a triangle mesh.

    Parameters
    ----------
    shape : Shape
    k : int
        Number of eigenpairs (default 100). One more is computed to tell whether
        the last group is complete; a group cut by ``k`` is left out.
    eps : float or "auto"
        Grouping threshold in units of the Weyl mean spacing ``4π/area``, or
        ``"auto"`` to decide multiplicities from the eigenfunctions (``gisif.invariants.multiplicity``).
    m : int
        Number of non-constant GISIFs in the SFE (with ``select="auto"``, the number
        that defines the self-map and the least number used).
    mass : {"voronoi", "barycentric"}
    operator : {"cotangent", "pbmh", "tufted"}, optional
        See ``gisif.spectral.operators.laplace_beltrami``; cotangent for meshes, pbmh for point clouds by default.
    cache : SpectrumCache, optional
        Reuse a spectrum computed before for the same vertices, faces and settings.
    progress : callable, optional
        Called with the name of each stage as it starts (the CLI prints them for large meshes).
    select : {"first", "auto"}
        Which GISIFs make the SFE: the first m non-constant ones (the paper), or the
        informative, measurably invariant ones (``gisif.invariants.embedding.stable_columns``).

    Returns
    -------
    Analysis
        ``params["warnings"]`` lists what validation reported but allowed (e.g. boundaries).

    Raises
    ------
    InvalidShapeError
        Listing every defect that makes the operator undefined (see ``gisif.shapes.shape.validate``);
        ``prepare`` repairs or splits such shapes.

    Examples
    --------
    >>> from gisif.synthetic import sphere
    >>> a = analyze(sphere(3).shape, k=25, m=4)
    >>> a.multiplicities.tolist()
    [1, 3, 5, 7, 9]
    """
    if k < 1:
        raise ParameterError(f"k must be >= 1, got {k}")
    warnings = [f.message for f in check_analyzable(shape, k)]
    timings = {}
    clock = time.perf_counter()

    def lap(stage: str) -> None:
        nonlocal clock
        now = time.perf_counter()
        timings[stage] = now - clock
        clock = now

    report = progress or (lambda stage: None)
    operator = operator or default_operator(shape)
    report("operators")
    L, s = laplace_beltrami(shape, mass=mass, operator=operator)
    lap("operators")
    report("spectrum")
    extended = cached_eigenpairs(shape, L, s, k + 1, operator, mass, cache)
    lap("spectrum")
    groups, evidence = choose_groups(extended, shape.V, eps, k)
    spectrum = extended.head(k)
    lap("groups")
    fields = gisifs(spectrum.eigenvectors, groups)
    lap("gisifs")
    columns, evidence = choose_columns(fields, s, shape.V, m, select, evidence)
    embedding = sfe(fields, s, columns)
    lap("embedding")
    params = {
        "k": k,
        "eps": parse_eps(eps),
        "eps_units": "4*pi/area (Weyl mean spacing)",
        "m": m,
        "select": select,
        "m_used": len(columns),
        "operator": operator,
        "mass": mass,
        "solver": spectrum.info,
        "dropped_incomplete_group": bool(groups.size == 0 or groups[-1, 1] < k),
        "next_eigenvalue": float(extended.eigenvalues[k]),
        "gisif_version": __version__,
        "warnings": warnings,
    }
    if not (np.isfinite(fields).all() and np.isfinite(embedding).all()):
        raise SolverError(f"{shape.name}: non-finite GISIFs; the spectrum is not usable")
    return Analysis(shape, spectrum, groups, fields, columns, embedding, params, timings, evidence)


def regroup(analysis: Analysis, eps: float | str, m: int, select: str = "first") -> Analysis:
    """The same spectrum grouped with another ε and embedded with another m (no new eigensolve).

    Only the eigenvalue after the k-th is stored, not its eigenvector; with
    ``eps="auto"`` the last group is dropped when that eigenvalue is close enough
    (``gisif.invariants.multiplicity.MAX_GAP``) that it might have belonged to it.
    """
    from dataclasses import replace

    from ..invariants.groups import weyl_spacing
    from ..invariants.multiplicity import MAX_GAP, auto_groups

    spectrum = analysis.spectrum
    following = analysis.params["next_eigenvalue"]
    if parse_eps(eps) == AUTO:
        groups, evidence = auto_groups(spectrum, analysis.shape.V)
        if (following - spectrum.eigenvalues[-1]) / weyl_spacing(spectrum.area) <= MAX_GAP:
            groups, evidence = groups[:-1], evidence[:-1]
    else:
        values = np.append(spectrum.eigenvalues, following)
        groups, evidence = complete_groups(group_eigenvalues(values, parse_eps(eps), spectrum.area), spectrum.k), []
    fields = gisifs(spectrum.eigenvectors, groups)
    columns, evidence = choose_columns(fields, spectrum.mass, analysis.shape.V, m, select, evidence)
    params = {**analysis.params, "eps": parse_eps(eps), "m": m, "select": select, "m_used": len(columns)}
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
    if components not in COMPONENT_POLICIES:
        raise ParameterError(f"unknown component policy '{components}'; use one of {', '.join(COMPONENT_POLICIES)}")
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
        raise InvalidShapeError("\n".join(f.message for f in errors), findings=errors)
    if shape.is_point_cloud or not any(f.code in splittable for f in findings):
        return [shape], notes, report
    parts = mesh_components(shape)
    usable = [p for p in parts if len(p) > k + 1]
    if not usable:
        raise ParameterError(f"{shape.name}: no connected component has more than {k + 1} vertices; lower --k")
    if len(parts) == 1:
        notes.append(f"dropped {shape.n_vertices - len(parts[0])} unreferenced vertices")
        return [shape.subset(parts[0])], notes, report
    if components == "largest":
        notes.append(f"{len(parts)} connected components: kept the largest ({len(parts[0])} of "
                     f"{shape.n_vertices} vertices); use --components all to analyze each")
        return [shape.subset(parts[0])], notes, report
    if len(usable) < len(parts):
        notes.append(f"left out {len(parts) - len(usable)} components with at most {k + 1} vertices")
    return [shape.subset(p, f"{shape.name}.c{i}") for i, p in enumerate(usable)], notes, report


def output_paths(out_dir: Path, stem: str) -> dict[str, Path]:
    """Where ``write_analysis`` puts each file."""
    return {ext: Path(out_dir) / f"{stem}.{ext}" for ext in ("npz", "ply", "json")}


def write_analysis(analysis: Analysis, out_dir: Path, force: bool = False,
                   extra: dict | None = None) -> dict[str, Path]:
    """Write ``STEM.npz``, ``STEM.ply`` and ``STEM.json`` into ``out_dir``.

    The three files are written to temporary names and renamed together when all
    are complete, so an interrupted run leaves none of them. If any of them exists
    and ``force`` is false, nothing is written.

    When the shape has ``source_ids`` (a component or a repaired mesh), the npz
    also holds ``source_vertex_ids``. ``extra`` is merged into the JSON summary.

    Returns
    -------
    dict
        ``{"npz": path, "ply": path, "json": path}``
    """
    paths = output_paths(out_dir, analysis.shape.name)
    refuse_existing(paths.values(), force)
    spec = analysis.spectrum
    ids = {} if analysis.shape.source_ids is None else {"source_vertex_ids": analysis.shape.source_ids}
    with atomic_paths(list(paths.values())) as (npz, ply, summary_json):
        write_npz(npz, {
            **ids,
            "eigenvalues": spec.eigenvalues,
            "eigenvectors": spec.eigenvectors,
            "mass": spec.mass,
            "groups": analysis.groups,
            "group_values": analysis.group_values,
            "gisifs": analysis.gisifs,
            "sfe_columns": analysis.sfe_columns,
            "sfe": analysis.sfe,
        })
        write_ply(ply, analysis.shape, {"gisif": analysis.gisifs, "sfe": analysis.sfe}, atomic=False)
        summary_json.write_text(to_json({**summary(analysis), **(extra or {})}))
    return paths


def read_analysis(shape: Shape, npz_path: Path) -> Analysis:
    """An analysis saved by ``write_analysis`` (``STEM.npz`` and ``STEM.json`` beside it), for ``shape``."""
    import json

    from ..errors import ShapeFileError

    npz_path = Path(npz_path)
    try:
        data = np.load(npz_path, allow_pickle=False)
        summary_data = json.loads(npz_path.with_suffix(".json").read_text())
        spectrum = Spectrum(data["eigenvalues"], data["eigenvectors"], data["mass"],
                            summary_data["parameters"].get("solver", {}))
        table_keys = {"group", "start", "stop", "eigenvalue", "multiplicity", "in_sfe"}
        evidence = [{key: value for key, value in row.items() if key not in table_keys}
                    for row in summary_data.get("groups", [])]
        result = Analysis(shape, spectrum, data["groups"], data["gisifs"], data["sfe_columns"], data["sfe"],
                          summary_data["parameters"], summary_data.get("timings", {}),
                          evidence if any(evidence) else [])
    except (OSError, ValueError, KeyError) as exc:
        raise ShapeFileError(f"{npz_path}: not a gisif result with its .json beside it ({exc})") from exc
    if spectrum.eigenvectors.shape[0] != shape.n_vertices:
        raise ShapeFileError(f"{npz_path} holds {spectrum.eigenvectors.shape[0]} vertices, the shape has "
                             f"{shape.n_vertices}; pass the shape it was computed for")
    return result


def summary(analysis: Analysis) -> dict:
    """The JSON summary: shape size, parameters, timings and the group table."""
    shape = analysis.shape
    return {
        "shape": {"name": shape.name, "vertices": shape.n_vertices,
                  "faces": 0 if shape.F is None else len(shape.F), "area": analysis.spectrum.area},
        "parameters": analysis.params,
        "timings": analysis.timings,
        "groups": analysis.group_table(),
    }
