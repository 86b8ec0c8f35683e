"""On-disk cache of spectra, keyed by the shape's arrays and everything that determines the solve.

Safe by construction: the key hashes each array's shape, dtype and bytes with the
operator, mass, k and ``CACHE_VERSION``; every entry carries a checksum of its
contents and is checked on load (checksum, array shapes against the problem, the
certificate ``complete: true``, and the residuals of a few eigenpairs against the
operator). A bad entry is deleted with a ``CacheWarning`` and the spectrum is
recomputed; a failure to write an entry is a warning too (the cache is optional).
The folder is kept below ``GISIF_CACHE_MAX_MB`` (default 2048) by removing the
least recently used entries.
"""

from __future__ import annotations

import hashlib
import json
import os
import warnings
from pathlib import Path

import numpy as np

from ..errors import GisifWarning, ParameterError
from ..shapes.io import write_npz
from ..shapes.shape import Shape
from .spectrum import MAX_BACKWARD_ERROR, Spectrum, backward_errors, eigenpairs

#: Bump when a change to the operators, the solver or the entry format changes results.
CACHE_VERSION = 3  # 3: keys hash array shapes and dtypes, entries carry a checksum
#: Default size cap of the cache folder, in MiB (``GISIF_CACHE_MAX_MB``).
DEFAULT_MAX_MB = 2048
#: Eigenpairs whose residuals are checked when an entry is loaded.
CHECKED_PAIRS = 3
ARRAYS = ("eigenvalues", "eigenvectors", "mass")


class CacheWarning(GisifWarning):
    """A cache entry was bad (and recomputed) or could not be written; results are unaffected."""


def default_cache_dir() -> Path:
    """``$GISIF_CACHE_DIR``, else ``$XDG_CACHE_HOME/gisif/spectra``, else ``~/.cache/gisif/spectra``."""
    if os.environ.get("GISIF_CACHE_DIR"):
        return Path(os.environ["GISIF_CACHE_DIR"])
    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return base / "gisif" / "spectra"


def max_cache_bytes() -> int:
    """``$GISIF_CACHE_MAX_MB`` (default 2048) in bytes; a value that is not a number >= 0 gives the default.

    Examples
    --------
    >>> max_cache_bytes() > 0
    True
    """
    try:
        megabytes = float(os.environ.get("GISIF_CACHE_MAX_MB", DEFAULT_MAX_MB))
    except ValueError:
        megabytes = DEFAULT_MAX_MB
    return int((megabytes if megabytes >= 0 else DEFAULT_MAX_MB) * 2**20)


def _hash_arrays(digest, arrays: dict) -> None:
    """Feed each array's name, shape, dtype and bytes to ``digest`` (so no two layouts share a key)."""
    for name, array in arrays.items():
        array = np.ascontiguousarray(array)
        digest.update(json.dumps([name, array.shape, array.dtype.str]).encode())
        digest.update(array.tobytes())


def spectrum_key(shape: Shape, **settings) -> str:
    """A hash of the vertices and faces (shapes, dtypes, bytes) and solver settings (operator, mass, k, …).

    Examples
    --------
    >>> from gisif.synthetic import sphere
    >>> s = sphere(1).shape
    >>> spectrum_key(s, k=10) == spectrum_key(s, k=10) != spectrum_key(s, k=11)
    True
    """
    digest = hashlib.sha256(json.dumps({"version": CACHE_VERSION, **settings}, sort_keys=True).encode())
    _hash_arrays(digest, {"V": shape.V, "F": np.empty((0, 3), np.int64) if shape.F is None else shape.F})
    digest.update(b"mesh" if shape.F is not None else b"cloud")
    return digest.hexdigest()[:32]


def entry_checksum(arrays: dict, info: str) -> str:
    """Checksum of an entry's arrays and info text.

    Examples
    --------
    >>> entry_checksum({"a": np.zeros(2)}, "{}") != entry_checksum({"a": np.ones(2)}, "{}")
    True
    """
    digest = hashlib.sha256(info.encode())
    _hash_arrays(digest, arrays)
    return digest.hexdigest()


class SpectrumCache:
    """Spectra saved as ``KEY.npz`` in one folder, verified when read.

    Examples
    --------
    >>> import tempfile
    >>> from gisif.synthetic import sphere
    >>> from gisif.spectral.operators import laplace_beltrami
    >>> from gisif.spectral.spectrum import eigenpairs
    >>> cache = SpectrumCache(tempfile.mkdtemp())
    >>> L, s = laplace_beltrami(sphere(1).shape)
    >>> spec = eigenpairs(L, s, k=4)
    >>> cache.put("abc", spec)
    >>> cache.get("abc", L, s, k=4).eigenvalues.shape
    (4,)
    """

    def __init__(self, directory: str | os.PathLike):
        if not isinstance(directory, (str, os.PathLike)):
            raise ParameterError(f"directory = {directory!r} must be a path", arguments=("directory",))
        self.directory = Path(directory)

    def path(self, key: str) -> Path:
        """The file of entry ``key``."""
        return self.directory / f"{key}.npz"

    def entries(self) -> list[Path]:
        """The entry files, least recently used first."""
        try:
            found = [p for p in self.directory.glob("*.npz") if p.is_file()]
            return sorted(found, key=lambda p: p.stat().st_mtime)
        except OSError:
            return []

    def get(self, key: str, L=None, s: np.ndarray | None = None, k: int | None = None) -> Spectrum | None:
        """The cached spectrum, or None if absent; a bad entry is deleted with a ``CacheWarning``.

        With ``L``, ``s`` and ``k`` the entry must also fit the problem: ``k`` pairs of
        ``len(s)`` vertices, the same mass, and accurate residuals for a few pairs.
        """
        path = self.path(key)
        if not path.is_file():
            return None
        try:
            spectrum = self._load(path)
            problem = _mismatch(spectrum, L, s, k)
        except Exception as exc:  # a damaged file fails in zipfile, zlib or numpy in many ways; all mean "bad"
            problem = f"unreadable: {type(exc).__name__}: {exc}"[:120]
        if problem:
            warnings.warn(f"cache entry {path} is bad ({problem}); it was removed and the spectrum recomputed",
                          CacheWarning, stacklevel=2)
            path.unlink(missing_ok=True)
            return None
        _touch(path)
        return spectrum

    @staticmethod
    def _load(path: Path) -> Spectrum:
        with np.load(path, allow_pickle=False) as data:
            arrays = {name: data[name] for name in ARRAYS}
            info_text, checksum = str(data["info"]), str(data["checksum"])
        if entry_checksum(arrays, info_text) != checksum:
            raise ValueError("checksum mismatch")
        return Spectrum(*(arrays[name] for name in ARRAYS), {**json.loads(info_text), "cached": True})

    def put(self, key: str, spectrum: Spectrum) -> None:
        """Save ``spectrum`` under ``key`` atomically, then keep the folder below the size cap.

        A failure to write is a ``CacheWarning``, never an error.
        """
        arrays = {name: np.asarray(getattr(spectrum, name)) for name in ARRAYS}
        info = json.dumps({key_: value for key_, value in spectrum.info.items() if key_ != "cached"})
        try:
            self.directory.mkdir(parents=True, exist_ok=True)
            write_npz(self.path(key), {**arrays, "info": info, "checksum": entry_checksum(arrays, info)})
        except OSError as exc:
            warnings.warn(f"could not write the spectrum cache in {self.directory} ({exc.strerror or exc}); "
                          "set GISIF_CACHE_DIR to a writable folder, or pass no cache", CacheWarning, stacklevel=2)
            return
        self.evict(max_cache_bytes())

    def size(self) -> int:
        """Bytes held by the entries."""
        return sum(_file_size(p) for p in self.entries())

    def evict(self, limit: int) -> list[Path]:
        """Remove the least recently used entries until the folder holds at most ``limit`` bytes."""
        entries = self.entries()
        total = sum(_file_size(p) for p in entries)
        removed = []
        for path in entries:
            if total <= limit:
                break
            total -= _file_size(path)
            path.unlink(missing_ok=True)
            removed.append(path)
        return removed

    def clear(self) -> int:
        """Remove every entry; return how many were removed."""
        return len(self.evict(0))


def _file_size(path: Path) -> int:
    try:
        return path.stat().st_size
    except OSError:
        return 0


def _touch(path: Path) -> None:
    """Mark an entry as recently used (for eviction); a read-only cache is still usable."""
    try:
        os.utime(path)
    except OSError:
        pass


def _mismatch(spectrum: Spectrum, L, s, k) -> str:
    """Why ``spectrum`` does not fit the problem ``(L, s, k)``, or ``""``."""
    values, vectors, mass = spectrum.eigenvalues, spectrum.eigenvectors, spectrum.mass
    if spectrum.info.get("complete") is not True:
        return "not certified complete"
    if values.ndim != 1 or vectors.shape != (mass.shape[0], values.shape[0]):
        return f"inconsistent shapes {values.shape}, {vectors.shape}, {mass.shape}"
    if k is not None and len(values) != k:
        return f"{len(values)} eigenpairs, expected {k}"
    if s is None:
        return ""
    if mass.shape != np.shape(s) or not np.allclose(mass, s, rtol=1e-12, atol=0):
        return "another mass matrix"
    picks = np.unique(np.linspace(0, len(values) - 1, CHECKED_PAIRS).round().astype(int))
    errors = backward_errors(L, mass, values[picks], vectors[:, picks])
    if not (np.all(np.isfinite(errors)) and errors.max() <= MAX_BACKWARD_ERROR):
        return f"residual {np.nanmax(errors):.1e} above {MAX_BACKWARD_ERROR:.0e}"
    return ""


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
    found = cache.get(key, L, s, k) if cache is not None else None
    if found is None:
        found = eigenpairs(L, s, k)
        if cache is not None:
            cache.put(key, found)
    return found
