"""Spectral: Laplace-Beltrami operators, certified eigenpairs (Spectrum) and the on-disk cache."""
