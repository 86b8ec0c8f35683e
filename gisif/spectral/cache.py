"""On-disk cache of spectra, keyed by the shape's arrays and everything that determines the solve."""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

import numpy as np

from ..shapes.io import write_npz
from ..shapes.shape import Shape
from .spectrum import Spectrum, eigenpairs

#: Bump when a change to the operators or the solver changes results.
CACHE_VERSION = 2  # 2: spectra certified complete (eigenvalue count)


def default_cache_dir() -> Path:
    """``$GISIF_CACHE_DIR``, else ``$XDG_CACHE_HOME/gisif/spectra``, else ``~/.cache/gisif/spectra``."""
    if os.environ.get("GISIF_CACHE_DIR"):
        return Path(os.environ["GISIF_CACHE_DIR"])
    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return base / "gisif" / "spectra"


def spectrum_key(shape: Shape, **settings) -> str:
    """A hash of the vertices, faces and solver settings (operator, mass, k, …).

    Examples
    --------
    >>> from gisif.synthetic import sphere
    >>> s = sphere(1).shape
    >>> spectrum_key(s, k=10) == spectrum_key(s, k=10) != spectrum_key(s, k=11)
    True
    """
    digest = hashlib.sha256()
    digest.update(np.ascontiguousarray(shape.V).tobytes())
    if shape.F is not None:
        digest.update(np.ascontiguousarray(shape.F).tobytes())
    digest.update(json.dumps({"version": CACHE_VERSION, **settings}, sort_keys=True).encode())
    return digest.hexdigest()[:32]


class SpectrumCache:
    """Spectra saved as ``KEY.npz`` in one folder.

    Examples
    --------
    >>> import tempfile
    >>> from gisif.synthetic import sphere
    >>> from gisif.spectral.operators import laplace_beltrami
    >>> from gisif.spectral.spectrum import eigenpairs
    >>> cache = SpectrumCache(tempfile.mkdtemp())
    >>> spec = eigenpairs(*laplace_beltrami(sphere(1).shape), k=4)
    >>> cache.put("abc", spec)
    >>> cache.get("abc").eigenvalues.shape
    (4,)
    """

    def __init__(self, directory: str | os.PathLike):
        self.directory = Path(directory)

    def path(self, key: str) -> Path:
        return self.directory / f"{key}.npz"

    def get(self, key: str) -> Spectrum | None:
        """The cached spectrum, or None if absent or unreadable (a damaged entry is ignored)."""
        path = self.path(key)
        if not path.is_file():
            return None
        try:
            with np.load(path, allow_pickle=False) as data:
                info = json.loads(str(data["info"]))
                return Spectrum(data["eigenvalues"], data["eigenvectors"], data["mass"], {**info, "cached": True})
        except (OSError, ValueError, KeyError):
            return None

    def put(self, key: str, spectrum: Spectrum) -> None:
        """Save ``spectrum`` under ``key`` (atomically)."""
        write_npz(self.path(key), {"eigenvalues": spectrum.eigenvalues, "eigenvectors": spectrum.eigenvectors,
                                   "mass": spectrum.mass, "info": json.dumps(spectrum.info)})


def cached_eigenpairs(shape: Shape, L, s: np.ndarray, k: int, operator: str, mass: str,
                      cache: SpectrumCache | None = None) -> Spectrum:
    """``eigenpairs(L, s, k)``, read from and stored in ``cache`` (keyed by shape, operator, mass, k) when given.

    Examples
    --------
    >>> import tempfile
    >>> from gisif.synthetic import sphere
    >>> from gisif.spectral.operators import laplace_beltrami
    >>> s = sphere(1).shape
    >>> cache = SpectrumCache(tempfile.mkdtemp())
    >>> first = cached_eigenpairs(s, *laplace_beltrami(s), 4, "cotangent", "voronoi", cache)
    >>> cached_eigenpairs(s, *laplace_beltrami(s), 4, "cotangent", "voronoi", cache).info["cached"]
    True
    """
    key = spectrum_key(shape, operator=operator, mass=mass, k=k)
    found = cache.get(key) if cache is not None else None
    if found is None:
        found = eigenpairs(L, s, k)
        if cache is not None:
            cache.put(key, found)
    return found
