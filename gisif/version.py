"""The package version (``gisif.__version__``), recorded in every result."""

__version__ = "0.1.0"

#: The distributions whose versions every result records beside gisif's.
DEPENDENCIES = ("numpy", "scipy", "libigl", "cholespy", "qdldl")


def versions() -> dict[str, str]:
    """Versions of gisif and of the numerical libraries that shaped a result ("not installed" if absent).

    Examples
    --------
    >>> sorted(versions())
    ['cholespy', 'gisif', 'libigl', 'numpy', 'qdldl', 'scipy']
    """
    from importlib import metadata

    found = {"gisif": __version__}
    for name in DEPENDENCIES:
        try:
            found[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            found[name] = "not installed"
    return found
