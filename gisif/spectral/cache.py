"""On-disk cache of spectra, keyed by the shape's arrays and everything that determines the solve.

Safe by construction:

- **It only touches its own files.** The folder holds a ``CACHEDIR.TAG`` written by gisif (the Cache
  Directory Tagging convention, which backup tools honour). A new folder, or one that holds only gisif's
  entries (an older gisif's untagged cache), gets the tag when the first entry is written; a folder without
  the tag that holds anything else is never written to, listed, evicted or cleared (a ``CacheWarning``, or
  for ``clear`` an error). Entries are ``KEY.npz`` with a 32-hex-digit key; no other file counts as an entry.
- **It proves what it returns.** The key hashes each array's shape, dtype and bytes with the operator,
  mass, k and ``CACHE_VERSION``; every entry carries a checksum of its contents; on load the npz headers
  are checked against the problem before anything is read, then every pair's residual, the
  S-orthonormality of the eigenvectors and the inertia count below the top eigenvalue (the same
  certificate as a fresh solve): an entry edited consistently (its checksum recomputed) is still refused.

A bad entry is deleted with a ``CacheWarning`` and the spectrum is recomputed; a failure to write an
entry is a warning too (the cache is optional). The folder is kept below ``GISIF_CACHE_MAX_MB``
(default 2048; ``inf``: no cap) by removing the least recently used entries.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import re
import warnings
from pathlib import Path

import numpy as np

from ..errors import GisifWarning, OutputExistsError, ParameterError, ShapeFileError, named
from ..files import claim, staged, write_text
from ..npz import npz_headers, read_npz, write_npz
from ..shapes.shape import Shape
from .spectrum import (MAX_BACKWARD_ERROR, MAX_GRAM_ERROR, Spectrum, backward_errors, count_shift, eigenpairs,
                       eigenvalue_count)

#: Bump when a change to the operators, the solver or the entry format changes results.
CACHE_VERSION = 4  # 3: keys hash array shapes and dtypes, entries carry a checksum; 4: block Lanczos from 12k vertices
#: Default size cap of the cache folder, in MiB (``GISIF_CACHE_MAX_MB``).
DEFAULT_MAX_MB = 2048
ARRAYS = ("eigenvalues", "eigenvectors", "mass")
#: The tag that marks a folder as gisif's cache (https://bford.info/cachedir/): its first line is the signature.
TAG_NAME = "CACHEDIR.TAG"
TAG_TEXT = ("Signature: 8a477f597d28d172789f06886806bc55\n"
            "# This file is a cache directory tag created by gisif (its spectrum cache).\n")
#: An entry's file name.
ENTRY_NAME = re.compile(r"^[0-9a-f]{32}\.npz$")


class CacheWarning(GisifWarning):
    """A cache entry was bad (and recomputed) or could not be written; results are unaffected."""


def default_cache_dir() -> Path:
    """``$GISIF_CACHE_DIR``, else ``$XDG_CACHE_HOME/gisif/spectra``, else ``~/.cache/gisif/spectra``."""
    if os.environ.get("GISIF_CACHE_DIR"):
        return Path(os.environ["GISIF_CACHE_DIR"])
    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return base / "gisif" / "spectra"


def max_cache_bytes() -> float:
    """``$GISIF_CACHE_MAX_MB`` (default 2048; ``inf`` for no cap) in bytes.

    A value that is not a number >= 0 gives the default, with a ``CacheWarning``.

    Examples
    --------
    >>> max_cache_bytes() > 0
    True
    """
    text = os.environ.get("GISIF_CACHE_MAX_MB", str(DEFAULT_MAX_MB))
    try:
        megabytes = float(text)
    except ValueError:
        megabytes = float("nan")
    if not megabytes >= 0:
        warnings.warn(f"GISIF_CACHE_MAX_MB = {text[:40]!r} is not a number of MiB >= 0 (or inf); the cache is "
                      f"capped at the default {DEFAULT_MAX_MB} MiB", CacheWarning, stacklevel=2)
        megabytes = DEFAULT_MAX_MB
    return math.inf if math.isinf(megabytes) else megabytes * 2**20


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
    """Spectra saved as ``KEY.npz`` in a folder tagged as gisif's (``CACHEDIR.TAG``), verified when read.

    Examples
    --------
    >>> import tempfile
    >>> from gisif.synthetic import sphere
    >>> from gisif.spectral.operators import laplace_beltrami
    >>> from gisif.spectral.spectrum import eigenpairs
    >>> cache = SpectrumCache(tempfile.mkdtemp())
    >>> L, s = laplace_beltrami(sphere(1).shape)
    >>> spec = eigenpairs(L, s, k=4)
    >>> key = "0123456789abcdef0123456789abcdef"
    >>> cache.put(key, spec)
    >>> cache.get(key, L, s, k=4).eigenvalues.shape
    (4,)
    """

    def __init__(self, directory: str | os.PathLike):
        if not isinstance(directory, (str, os.PathLike)):
            raise ParameterError(f"{named('directory')} = {directory!r} must be a path")
        self.directory = Path(directory)

    def path(self, key: str) -> Path:
        """The file of entry ``key`` (32 hex digits, as ``spectrum_key`` makes them)."""
        if not ENTRY_NAME.match(f"{key}.npz"):
            raise ParameterError(f"{named('key')} = {key!r} is not a cache key (32 hex digits)")
        return self.directory / f"{key}.npz"

    def owned(self) -> bool:
        """Whether the folder carries gisif's ``CACHEDIR.TAG`` (only then does the cache list or remove files)."""
        try:
            return (self.directory / TAG_NAME).read_text(errors="replace").startswith(TAG_TEXT)
        except OSError:
            return False

    def _adopt(self) -> bool:
        """Tag the folder as the cache when it is new, or holds only gisif's entries (an older gisif's cache,
        which had no tag: each file has an entry's name and an entry's arrays); whether it is the cache now."""
        if self.owned():
            return True
        self.directory.mkdir(parents=True, exist_ok=True)
        if not all(_entry_file(path) for path in self.directory.iterdir()):
            return False
        with staged([self.directory / TAG_NAME]) as (tag,):
            write_text(tag, TAG_TEXT)
        return self.owned()

    def holds(self, key: str) -> bool:
        """Whether the cache has an entry for ``key`` (not yet verified: ``get`` does that)."""
        return self.owned() and self.path(key).is_file()

    def entries(self) -> list[Path]:
        """The entry files, least recently used first (none when the folder is not the cache)."""
        if not self.owned():
            return []
        try:
            found = [p for p in self.directory.iterdir() if ENTRY_NAME.match(p.name) and p.is_file()
                     and not p.is_symlink()]
            return sorted(found, key=lambda p: p.stat().st_mtime)
        except OSError:
            return []

    def get(self, key: str, L=None, s: np.ndarray | None = None, k: int | None = None) -> Spectrum | None:
        """The cached spectrum, or None if absent; a bad entry is deleted with a ``CacheWarning``.

        With ``L``, ``s`` and ``k`` the entry must also be a certified spectrum of that problem:
        ``k`` pairs of ``len(s)`` vertices (checked in the file's headers before it is read), the
        same mass, every pair's residual, S-orthonormal vectors and the inertia count (``_mismatch``).
        """
        path = self.path(key)
        if not path.is_file() or not self.owned():
            return None
        try:
            spectrum = self._load(path, None if s is None else len(s), k)
            problem = _mismatch(spectrum, L, s, k)
        except Exception as exc:  # a damaged file fails in zipfile, zlib or numpy in many ways; all mean "bad"
            problem = f"unreadable: {type(exc).__name__}: {exc}"[:160]
        if problem:
            warnings.warn(f"cache entry {path} is bad ({problem}); it was removed and the spectrum recomputed",
                          CacheWarning, stacklevel=2)
            path.unlink(missing_ok=True)
            return None
        _touch(path)
        return spectrum

    @staticmethod
    def _load(path: Path, n: int | None, k: int | None) -> Spectrum:
        expected = {"eigenvalues": (k or "k",), "eigenvectors": (n or "n", k or "k"), "mass": (n or "n",),
                    "info": (), "checksum": ()}
        data = read_npz(path, expected)
        arrays = {name: data[name] for name in ARRAYS}
        info_text, checksum = str(data["info"]), str(data["checksum"])
        if entry_checksum(arrays, info_text) != checksum:
            raise ValueError("checksum mismatch")
        return Spectrum(*(arrays[name] for name in ARRAYS), {**json.loads(info_text), "cached": True})

    def put(self, key: str, spectrum: Spectrum) -> None:
        """Save ``spectrum`` under ``key`` atomically, then keep the folder below the size cap.

        A failure to write, or a folder that is not the cache, is a ``CacheWarning``, never an error.
        """
        arrays = {name: np.asarray(getattr(spectrum, name)) for name in ARRAYS}
        info = json.dumps({key_: value for key_, value in spectrum.info.items() if key_ != "cached"})
        try:
            if not self._adopt():
                warnings.warn(f"{self.directory} holds other files and no gisif {TAG_NAME}, so it is not used as "
                              "the spectrum cache; set GISIF_CACHE_DIR to a new or empty folder", CacheWarning,
                              stacklevel=2)
                return
            write_npz(self.path(key), {**arrays, "info": info, "checksum": entry_checksum(arrays, info)})
        except (OSError, OutputExistsError) as exc:
            warnings.warn(f"could not write the spectrum cache in {self.directory} "
                          f"({getattr(exc, 'strerror', None) or exc}); set GISIF_CACHE_DIR to a writable folder, or "
                          "pass no cache", CacheWarning, stacklevel=2)
            return
        self.evict(max_cache_bytes())

    def size(self) -> int:
        """Bytes held by the entries."""
        return sum(_file_size(p) for p in self.entries())

    def evict(self, limit: float) -> list[Path]:
        """Remove the least recently used entries until they hold at most ``limit`` bytes (an entry being
        written or read by another run is left), and the temporary folders of writes that died."""
        entries = self.entries()
        total = sum(_file_size(p) for p in entries)
        removed = []
        for path in entries:
            if total <= limit:
                break
            size = _file_size(path)
            if _remove_unclaimed(path):
                total -= size
                removed.append(path)
        if self.owned():
            for stage in self.directory.glob(".*.npz.*.stage"):
                entry = self.directory / stage.name[1:].split(".", 2)[0]
                if ENTRY_NAME.match(f"{entry.name}.npz"):
                    _remove_unclaimed(entry.with_suffix(".npz"), keep=True)  # the claim removes dead stages
        return removed

    def clear(self) -> int:
        """Remove every entry; return how many were removed.

        Raises
        ------
        ParameterError
            If the folder exists but is not a gisif cache (no ``CACHEDIR.TAG`` of gisif's): nothing is removed.
        """
        if self.directory.exists() and not self.owned():
            raise ParameterError(f"{self.directory} is not a gisif spectrum cache (it has no {TAG_NAME} written by "
                                 "gisif); nothing was removed; set GISIF_CACHE_DIR to gisif's cache folder")
        return len(self.evict(0))


#: The files an untagged folder may hold to be taken as gisif's cache: entries, and the temporaries and claims
#: of their writes (this gisif's ``.KEY.npz.claim`` and ``.KEY.npz.*.stage``, an older one's ``.KEY.npz.*.part.npz``).
_ENTRY_TEMPORARY = re.compile(r"^\.[0-9a-f]{32}\.npz\.(claim|.+\.stage|.+\.part\.npz)$")


def _entry_file(path: Path) -> bool:
    """Whether ``path`` is one of gisif's cache files by its name and, for an entry, its arrays' headers."""
    if _ENTRY_TEMPORARY.match(path.name):
        return True
    if not (ENTRY_NAME.match(path.name) and path.is_file() and not path.is_symlink()):
        return False
    try:
        return set(npz_headers(path)) == {*ARRAYS, "info", "checksum"}
    except ShapeFileError:
        return False


def _remove_unclaimed(path: Path, keep: bool = False) -> bool:
    """Remove ``path`` (with ``keep``: only dead temporary folders of it) unless another run holds its claim."""
    try:
        with claim([path], force=True):
            if not keep:
                path.unlink(missing_ok=True)
    except OutputExistsError:
        return False
    return True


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
    """Why ``spectrum`` is not a certified spectrum of the problem ``(L, s, k)``, or ``""``.

    Without ``L`` and ``s`` only its shapes and its record are checked. With them, as for a fresh solve
    (``certificate_mismatch``).
    """
    values, vectors, mass = spectrum.eigenvalues, spectrum.eigenvectors, spectrum.mass
    if spectrum.info.get("complete") is not True:
        return "not certified complete"
    if values.ndim != 1 or vectors.shape != (mass.shape[0], values.shape[0]):
        return f"inconsistent shapes {values.shape}, {vectors.shape}, {mass.shape}"
    if k is not None and len(values) != k:
        return f"{len(values)} eigenpairs, expected {k}"
    if s is None:
        return ""
    return certificate_mismatch(spectrum, L, s)


def certificate_mismatch(spectrum: Spectrum, L, s: np.ndarray, tolerance: float = MAX_BACKWARD_ERROR) -> str:
    """Why ``spectrum`` is not a certified spectrum of ``L φ = λ diag(s) φ``, or ``""``: its mass must be ``s``, every
    pair's backward error and ``ΦᵀSΦ − I`` at most ``tolerance`` (a fresh solve's bars by default), its eigenvalues
    finite and ascending, and the inertia count below ``count_shift`` equal to the pairs found there (no eigenvalue
    missing or invented; ``eigenvalue_count``).

    Examples
    --------
    >>> from gisif.synthetic import sphere
    >>> from gisif.spectral.operators import laplace_beltrami
    >>> L, s = laplace_beltrami(sphere(1).shape)
    >>> spectrum = eigenpairs(L, s, 9)
    >>> certificate_mismatch(spectrum, L, s)
    ''
    >>> copied = Spectrum(spectrum.eigenvalues[[0, 1, 1, 2]], spectrum.eigenvectors[:, [0, 1, 1, 2]], s)
    >>> certificate_mismatch(copied, L, s)
    'eigenvectors not S-orthonormal (error 1.0e+00)'
    """
    values, vectors, mass = spectrum.eigenvalues, np.asarray(spectrum.eigenvectors, dtype=np.float64), spectrum.mass
    if mass.shape != np.shape(s) or not np.allclose(mass, s, rtol=max(1e-12, tolerance), atol=0):
        return "another mass matrix"
    if not (np.isfinite(values).all() and np.isfinite(vectors).all()) or np.any(np.diff(values) < 0):
        return "eigenvalues not finite and ascending"
    errors = backward_errors(L, mass, values, vectors)
    if not errors.max() <= tolerance:
        return f"residual of pair {int(np.nanargmax(errors))} is {np.nanmax(errors):.1e} > {tolerance:.0e}"
    gram_error = np.abs(vectors.T @ (mass[:, None] * vectors) - np.eye(len(values))).max()
    if not gram_error <= max(MAX_GRAM_ERROR, tolerance):
        return f"eigenvectors not S-orthonormal (error {gram_error:.1e})"
    sigma = count_shift(values, float(mass.sum()))
    count, found = eigenvalue_count(L, mass, sigma), int(np.count_nonzero(values < sigma))
    if count != found:
        return f"{count} eigenvalues lie below {sigma:.6g}, the entry has {found}"
    return ""


def cached_eigenpairs(shape: Shape, L, s: np.ndarray, k: int, operator: str, mass: str,
                      cache: SpectrumCache | None = None, workers: int = 1) -> Spectrum:
    """``eigenpairs(L, s, k, workers)``, read from and stored in ``cache`` (keyed by shape, operator, mass, k) when
    given.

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
        found = eigenpairs(L, s, k, workers)
        if cache is not None:
            cache.put(key, found)
    return found
