"""Invariants: eigenvalue groups, GISIFs and HKS/WKS/ADF, the SFE/SFD, GISIF selection and the SFD self-map."""
