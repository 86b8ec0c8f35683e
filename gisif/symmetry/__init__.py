"""Symmetry: orbits, mirror maps and symmetry-aware segmentation."""
