"""The package version (``gisif.__version__``), recorded in every result."""

__version__ = "0.1.0"
