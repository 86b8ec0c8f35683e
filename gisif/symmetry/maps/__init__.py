"""The functional-map toolkit of self-maps: functional maps and their projections (``fmaps``), point maps
(``pointmaps``), ZoomOut with a projection step (``zoomout``), sign patterns of the low eigenfunctions (``signs``)
and ground-truth-free measures of a map (``measures``)."""
