"""The camera's named directions and up axes, the choices of ``gisif render --view`` and ``--up``: plain tuples, so
the command line lists them without loading numpy (``gisif.app.figures`` places the camera)."""

#: Camera directions (from the shape towards the camera) in the shape's frame (``gisif.app.viewer.shape_frame``):
#: +y is the shape's up, +z its broadest side (``front``), +x the side 90° from it; ``iso`` between the three.
VIEWS = {"front": (0.0, 0.0, 1.0), "back": (0.0, 0.0, -1.0), "side": (1.0, 0.0, 0.0), "top": (0.0, 1.0, 0.0),
         "iso": (1.0, 0.8, 1.0)}
#: The shape's up axis in a picture: a coordinate axis, or ``auto`` (``gisif.app.viewer.up_axis``).
UPS = ("x", "y", "z", "auto")
