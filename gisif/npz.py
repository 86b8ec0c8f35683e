"""Arrays in ``.npz`` files: written through ``gisif.files`` (claimed, staged, renamed), and read only after their
headers show the shapes the caller expects (no zip bomb or forged header allocates more than the expected arrays).
"""

from __future__ import annotations

import os
import zipfile
from pathlib import Path

import numpy as np

from .errors import ShapeFileError
from .files import create, staged


def write_npz(path: str | os.PathLike, arrays: dict, atomic: bool = True, compressed: bool = False) -> None:
    """Write arrays to ``path`` as an ``.npz`` (deflated when ``compressed``).

    Staged and renamed (``staged``); ``atomic=False`` writes a new file at ``path`` itself
    (a temporary path inside ``staged``).

    Examples
    --------
    >>> import tempfile
    >>> path = Path(tempfile.mkdtemp()) / "a.npz"
    >>> write_npz(path, {"x": np.arange(3)})
    >>> np.load(path)["x"].tolist()
    [0, 1, 2]
    """
    if atomic:
        with staged([path]) as (tmp,):
            write_npz(tmp, arrays, atomic=False, compressed=compressed)
        return
    save = np.savez_compressed if compressed else np.savez
    with create(path) as fh:
        save(fh, **arrays)


#: Expected array shapes for ``read_npz``: a tuple per array, ``None`` for a dimension any size may take.
Shapes = dict[str, tuple]


def npz_headers(path: str | os.PathLike) -> dict[str, tuple[tuple[int, ...], np.dtype]]:
    """Each array's shape and dtype from the headers of an ``.npz``, reading no array data.

    Raises ``ShapeFileError`` for a file that is not an npz of plain arrays, or whose
    members' sizes do not match their headers (a forged or damaged file).

    Examples
    --------
    >>> import tempfile
    >>> path = Path(tempfile.mkdtemp()) / "a.npz"
    >>> write_npz(path, {"x": np.zeros((2, 3))})
    >>> npz_headers(path)
    {'x': ((2, 3), dtype('float64'))}
    """
    path = Path(path)
    headers = {}
    try:
        with zipfile.ZipFile(path) as archive:
            for member in archive.infolist():
                if not member.filename.endswith(".npy"):
                    raise ValueError(f"member {member.filename!r} is not an array")
                with archive.open(member) as fh:
                    shape, dtype = _array_header(fh)
                    offset = fh.tell()
                if dtype.hasobject:
                    raise ValueError(f"array {member.filename!r} holds Python objects")
                if member.file_size != offset + int(np.prod(shape, dtype=np.int64)) * dtype.itemsize:
                    raise ValueError(f"array {member.filename!r}: its size does not match its header")
                headers[member.filename[:-4]] = (tuple(shape), dtype)
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as exc:
        raise ShapeFileError(f"{path}: not a valid .npz of arrays ({exc})") from exc
    return headers


def _array_header(fh) -> tuple[tuple[int, ...], np.dtype]:
    """Shape and dtype from an ``.npy`` stream's header (versions 1.0 and 2.0; 3.0 is 2.0 in UTF-8)."""
    version = np.lib.format.read_magic(fh)
    read = np.lib.format.read_array_header_1_0 if version == (1, 0) else np.lib.format.read_array_header_2_0
    shape, _, dtype = read(fh)
    return tuple(shape), dtype


def read_npz(path: str | os.PathLike, expected: Shapes, optional: Shapes | None = None) -> dict:
    """The arrays of an ``.npz`` named in ``expected``, after their headers showed the expected shapes.

    Parameters
    ----------
    path : the file
    expected : ``{name: shape}``; a shape is a tuple whose entries are ints, ``None`` (any size), or
        a name (a string) for a size that must agree wherever the name appears.
    optional : arrays read, with the same checks, when the file has them.

    Raises
    ------
    ShapeFileError
        An expected array is missing, or an array has another number of dimensions or sizes.

    Examples
    --------
    >>> import tempfile
    >>> path = Path(tempfile.mkdtemp()) / "a.npz"
    >>> write_npz(path, {"values": np.zeros(3), "vectors": np.zeros((5, 3))})
    >>> read_npz(path, {"values": ("k",), "vectors": (None, "k")})["vectors"].shape
    (5, 3)
    >>> read_npz(path, {"values": ("k",), "vectors": (None, 2)})
    Traceback (most recent call last):
    ...
    gisif.errors.ShapeFileError: ...a.npz: array 'vectors' has shape (5, 3), expected (*, 2)
    """
    path = Path(path)
    headers = npz_headers(path)
    missing = [name for name in expected if name not in headers]
    if missing:
        raise ShapeFileError(f"{path}: no array {missing[0]!r}; not the file expected")
    wanted = {**expected, **{name: shape for name, shape in (optional or {}).items() if name in headers}}
    sizes: dict[str, int] = {}
    for name, want in wanted.items():
        shape = headers[name][0]
        if len(shape) != len(want) or not all(_fits(have, size, sizes) for have, size in zip(shape, want)):
            shown = ", ".join("*" if size is None else str(sizes.get(size, size)) for size in want)
            shown += "," * (len(want) == 1)
            raise ShapeFileError(f"{path}: array {name!r} has shape {shape}, expected ({shown})")
    try:
        with np.load(path, allow_pickle=False) as data:
            return {name: data[name] for name in wanted}
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as exc:
        raise ShapeFileError(f"{path}: damaged ({type(exc).__name__}: {exc})") from exc


def _fits(have: int, size, sizes: dict[str, int]) -> bool:
    if size is None:
        return True
    if isinstance(size, str):
        return sizes.setdefault(size, have) == have
    return have == size
