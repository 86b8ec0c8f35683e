"""Invariants: eigenvalue groups, GISIFs and HKS/WKS/ADF, the SFE/SFD and GISIF selection."""
