"""The group search: every intrinsic symmetry as a map, and the group they form.

``pipeline`` (the steps of ``symmetries``), ``anchors`` (the initial maps), ``search`` (``GroupSearch``: candidates
refined, verified and kept when new), ``table`` (the multiplication table and a consistent group),
``names`` (the point group's name), ``report`` (``Symmetries`` and its npz and JSON forms).
"""

from .pipeline import symmetries
from .report import Symmetries

__all__ = ["Symmetries", "symmetries"]
