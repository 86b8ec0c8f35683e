"""On-disk cache of spectra, keyed by the shape's arrays and everything that determines the solve."""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

import numpy as np

from .io import atomic_path
from .shape import Shape
from .spectrum import Spectrum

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
    >>> from gisif.operators import laplace_beltrami
    >>> from gisif.spectrum import eigenpairs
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
        with atomic_path(self.path(key)) as tmp, open(tmp, "wb") as fh:
            np.savez(fh, eigenvalues=spectrum.eigenvalues, eigenvectors=spectrum.eigenvectors,
                     mass=spectrum.mass, info=json.dumps(spectrum.info))
