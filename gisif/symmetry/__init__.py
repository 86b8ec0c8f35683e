"""Intrinsic symmetry from the spectrum, in four sub-packages that show the method: the functional-map toolkit
(``maps``), the mirror search (``mirror``), the group search (``group``) and the applications (``applications``:
orbits, segmentation). Each takes a ``SymmetryInput`` (``inputs``) and its parameters (``params``)."""
