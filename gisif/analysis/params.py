"""The analysis parameters: one frozen value with the defaults, their validation and their JSON form.

``analyze``, ``regroup``, the command line, batch runs and the viewer all take a
``Params``; the defaults live here and nowhere else. ``Params()`` gives the
measured best choices (automatic multiplicities and GISIF selection, see the
docs/grouping.md, "Defaults"), ``Params.paper()`` the paper's fixed ε = 0.1 and first m GISIFs.

The names a user chooses from (operators, lumpings, GISIF selections, component policies) are
here too, and nothing numerical is imported: the command line builds its option tables and ``--help`` from this
module without loading numpy.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from ..checks import choice, integer, replaced
from ..errors import ParameterError, named

#: Eigenpairs computed by default.
DEFAULT_K = 100
#: Non-constant GISIFs of the symmetry-factored embedding by default.
DEFAULT_M = 15
#: The paper's threshold, in units of the Weyl mean spacing 4π/area (``Params.paper()``).
PAPER_EPS = 0.1
#: The ``eps`` (and ``select``) value that decides from the eigenfunctions (``gisif.invariants.multiplicity``,
#: ``gisif.invariants.selection``).
AUTO = "auto"
#: Largest fixed grouping threshold: eigenvalues this many mean spacings apart are never one repeated value.
MAX_EPS = 10.0
#: Ways to choose the SFE's GISIFs: the paper's first m, or the informative, measurably invariant ones.
SELECTIONS = ("first", AUTO)
#: The lumped masses of the cotangent operator (``gisif.spectral.operators.MASS_TYPES`` computes each).
MASSES = ("voronoi", "barycentric")
#: The Laplace–Beltrami operators by name, with their line in ``--help`` (``gisif.spectral.operators.BUILDERS``
#: builds each); ``None`` picks ``gisif.spectral.operators.default_operator``.
OPERATORS = {
    "cotangent": "cotangent stiffness and lumped mass (meshes, the default)",
    "pbmh": "point-based manifold harmonics, Liu et al. 2012 (the default for point clouds)",
    "tufted": "the tufted robust Laplacian, Sharp & Crane 2020 (meshes and point clouds)",
}
#: Of a shape with several connected components, ``analyze`` takes the largest or each one.
COMPONENT_POLICIES = ("largest", "all")


def parse_eps(value) -> float | str:
    """A grouping threshold as given by a user: ``"auto"`` or a number in ``[0, MAX_EPS]`` (Weyl units).

    Examples
    --------
    >>> parse_eps("0.25"), parse_eps("auto")
    (0.25, 'auto')
    """
    if isinstance(value, str) and value.strip().lower() == AUTO:
        return AUTO
    try:
        eps = float(value) if not isinstance(value, (bool, complex)) else float("nan")
    except (TypeError, ValueError):
        eps = float("nan")
    if not 0 <= eps <= MAX_EPS:
        raise ParameterError(f"{named('eps')} = {value!r} must be a number in [0, {MAX_EPS:g}] (Weyl units) or 'auto'")
    return eps


@dataclass(frozen=True)
class Params:
    """What an analysis is computed with.

    Parameters
    ----------
    k : int
        Number of eigenpairs (one more is computed to tell whether the last group is complete).
    eps : float or "auto"
        Grouping threshold in units of the Weyl mean spacing ``4π/area``, or ``"auto"``
        to decide multiplicities from the eigenfunctions (``gisif.invariants.multiplicity``).
    m : int
        Number of non-constant GISIFs in the SFE (with ``select="auto"``, the number that
        defines the self-map and the least number used).
    select : {"auto", "first"}
        The SFE's GISIFs: the informative, measurably invariant ones, or the first m (the paper).
    mass : {"voronoi", "barycentric"}
        Lumped mass of the cotangent operator.
    operator : {"cotangent", "pbmh", "tufted"} or None
        None: cotangent for meshes, pbmh for point clouds.

    Examples
    --------
    >>> Params()
    Params(k=100, eps='auto', m=15, select='auto', mass='voronoi', operator=None)
    >>> Params.paper(k=60).eps, Params.paper().select
    (0.1, 'first')
    >>> Params(eps="0.2").replace(m=8).to_json()["eps"]
    0.2
    >>> Params(k=0)
    Traceback (most recent call last):
    ...
    gisif.errors.ParameterError: k = 0 must be an integer >= 1; pass a larger k
    """

    k: int = DEFAULT_K
    eps: float | str = AUTO
    m: int = DEFAULT_M
    select: str = AUTO
    mass: str = "voronoi"
    operator: str | None = None

    def __post_init__(self):
        for name in ("k", "m"):
            object.__setattr__(self, name, integer(getattr(self, name), name, low=1))
        object.__setattr__(self, "eps", parse_eps(self.eps))
        choice(self.select, SELECTIONS, "select")
        choice(self.mass, MASSES, "mass")
        if self.operator is not None:
            choice(self.operator, tuple(OPERATORS), "operator")

    @classmethod
    def paper(cls, **changes) -> Params:
        """The paper's choices: fixed ε = 0.1 Weyl spacings and the first m GISIFs (other fields as given)."""
        return cls(**{"eps": PAPER_EPS, "select": "first", **changes})

    def replace(self, **changes) -> Params:
        """A copy with some fields changed (validated again)."""
        return replaced(self, changes, "analysis")

    def to_json(self) -> dict:
        """The fields as a JSON-ready dict."""
        return dataclasses.asdict(self)

    @classmethod
    def from_json(cls, data: dict) -> Params:
        """The parameters stored in a result's JSON (other keys, such as results, are ignored)."""
        return cls(**{f.name: data[f.name] for f in dataclasses.fields(cls) if f.name in data})
