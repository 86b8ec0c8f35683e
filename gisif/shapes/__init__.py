"""Shapes: the Shape value, reading and writing files, validation, repair, geodesic distances (heat method)."""
