"""The applications of the symmetry tools: symmetry orbits (``orbits``) and symmetry-aware segmentation
(``segmentation``)."""
