"""The mirror search: the map of a shape's dominant reflection, refined, reported and accepted or not.

``pipeline`` (the steps of ``mirror_maps``), ``candidates`` (the starts and their scores), ``refinement`` (the
steps that refine a map, ``REFINEMENT_STEPS``), ``involution`` (its ZoomOut among involutions), ``report``
(``MapReport``, ``MirrorMaps`` and their npz and JSON forms).
"""

from .pipeline import mirror_maps
from .refinement import refine_mirror
from .report import MapReport, MirrorMaps, accepted_mirror, mirror_report

__all__ = ["MapReport", "MirrorMaps", "accepted_mirror", "mirror_maps", "mirror_report", "refine_mirror"]
