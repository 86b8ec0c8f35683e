"""What a mirror map looks like without ground truth, whether it is accepted as a mirror, and the mirror search's
result with its npz and JSON forms (``MirrorMaps.as_arrays``, ``MirrorMaps.to_json``: ``gisif mirror`` writes
these)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from ...errors import Text, named
from ...shapes.shape import compact_repr
from ..inputs import SymmetryInput
from ..maps.measures import GeodesicDistortion, confidence, map_signals
from ..params import MirrorParams
from .acceptance import THRESHOLD, acceptance


@dataclass(frozen=True)
class MapReport:
    """What a mirror map looks like without ground truth, and whether it is accepted as a mirror.

    Attributes
    ----------
    fixed_fraction : float, area fraction moved by at most ``fixed_band``·√area (``fixed_fraction``)
    orientation : float or None, ``map_orientation`` (+1 keeps, −1 reverses; None for a point cloud)
    distortion : float, the mean geodesic distortion / √area (``GeodesicDistortion``)
    confidence : float, ``confidence`` of that distortion against a random map's
    accepted : bool
    reason : str, why it is not accepted and what to try ("" when accepted)
    involution : float, the share of vertices ``v`` with ``T(T(v)) = v`` (``involution_share``)
    tear : float or None, the share of edges the map stretches by more than 0.1·√area (``torn_edges``; None for a
        point cloud)
    residual : float, the eigenspace residual of the first 30 eigenfunctions (``eigenspace_residual``)
    probability : float or None, the acceptance classifier's probability that the map is the mirror
        (``gisif.symmetry.mirror.acceptance``; None for a point cloud)
    """

    fixed_fraction: float
    orientation: float | None
    distortion: float
    confidence: float
    accepted: bool
    reason: str = ""
    involution: float = float("nan")
    tear: float | None = None
    residual: float = float("nan")
    probability: float | None = None

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)


#: What to try when a mirror map is rejected (the CLI says the arguments as its options).
ADVICE = Text(f"a larger {named('refine_k')}, {named('repair', True)} (a mesh with defects) or "
              f"{named('operator', 'pbmh')}")


def mirror_report(x: SymmetryInput, T: np.ndarray, params: MirrorParams,
                  distortion: GeodesicDistortion | None = None) -> MapReport:
    """``MapReport`` of a mirror map ``T`` of ``x`` under ``params``. Accepted on a mesh when it reverses the
    orientation (``map_orientation`` at most ``max_orientation``), moves all but at most ``max_fixed`` of the area by
    more than ``fixed_band``·√area, and the acceptance classifier (``gisif.symmetry.mirror.acceptance``) gives it at
    least ``THRESHOLD``; on a point cloud (no orientation, no edges) by the fixed area alone.

    Examples
    --------
    >>> import gisif.synthetic
    >>> c = gisif.synthetic.creature(1)
    >>> x = gisif.analyze(c.shape, k=20).symmetry_input(20)
    >>> mirror_report(x, c.perms[1], MirrorParams()).accepted
    True
    >>> for part in mirror_report(x, c.perms[0], MirrorParams()).reason.split("); ")[:2]:
    ...     print(part)
    it keeps the orientation (+1.00; a mirror reverses it, −1; accepted up to -0.75
    it fixes 100% of the area (at most 30%)
    """
    distortion = distortion or GeodesicDistortion.sampled(x.geodesics, x.spectrum.mass, params.sources, 1000,
                                                          params.seed)
    signals = map_signals(x, T, params, distortion)
    mesh = x.shape.F is not None
    orientation = signals["orientation"] if mesh else None
    trust = float(confidence(signals["distortion"], distortion.random_map()))
    reasons = []
    if mesh and not orientation <= params.max_orientation:
        what = "keeps" if orientation >= 0 else "reverses only part of"
        reasons.append(f"it {what} the orientation ({orientation:+.2f}; a mirror reverses it, −1; accepted up to "
                       f"{params.max_orientation:+.2f})")
    if signals["fixed"] > params.max_fixed:
        reasons.append(f"it fixes {signals['fixed']:.0%} of the area (at most {params.max_fixed:.0%})")
    probability = None
    if mesh:
        probability, worst = acceptance(signals)
        if probability < THRESHOLD:
            reasons.append(f"the acceptance classifier gives {probability:.2f} (at least {THRESHOLD:.2f}): {worst}")
    return MapReport(signals["fixed"], orientation, signals["distortion"], trust, not reasons, "; ".join(reasons),
                     signals["involution"], signals["tear"] if mesh else None, signals["residual"], probability)


@dataclass(frozen=True, eq=False, repr=False)
class MirrorMaps:
    """``mirror_maps``'s result: the ``raw`` and ``refined`` maps (each vertex's mirror partner), their
    ``reports`` (``"raw"``, ``"refined"``: ``MapReport``), the ``candidates`` tried, the start ``chosen`` and the
    projection it was refined with (``kept``), the ``hypotheses`` (one per ``MirrorParams.kept``) and the
    ``refine_k`` it was refined to."""

    raw: np.ndarray
    refined: np.ndarray
    reports: dict
    candidates: list
    chosen: str
    kept: int
    hypotheses: list
    refine_k: int

    def __repr__(self) -> str:
        report = self.reports["refined"]
        return compact_repr("MirrorMaps", refined=self.refined, chosen=self.chosen, kept=self.kept,
                            accepted=report.accepted)

    @property
    def involution(self) -> float:
        """Fraction of the vertices ``v`` with ``refined[refined[v]] == v``."""
        return float(np.mean(self.refined[self.refined] == np.arange(len(self.refined))))

    def as_arrays(self) -> dict:
        """The npz form (``gisif mirror --out``): ``raw``, ``refined``, ``refine_k`` and each report's numbers as
        ``raw_*``/``refined_*`` (an orientation of None as NaN)."""
        return {"raw": self.raw, "refined": self.refined, "refine_k": self.refine_k,
                **{f"{name}_{key}": np.nan if value is None else value
                   for name, report in self.reports.items() for key, value in report.as_dict().items()
                   if key != "reason"}}

    def to_json(self) -> dict:
        """The JSON form (``gisif mirror --json``): vertices, the involution share, each report, the chosen start."""
        return {"vertices": len(self.refined), "involution": self.involution,
                "maps": {name: report.as_dict() for name, report in self.reports.items()}, "chosen": self.chosen}


def accepted_mirror(found: MirrorMaps) -> np.ndarray | None:
    """The refined map as a (1, n) array of verified symmetry maps when its report accepts it as a mirror,
    else None (the form ``gisif.symmetry_orbit`` takes as ``maps``)."""
    return found.refined[None, :] if found.reports["refined"].accepted else None
