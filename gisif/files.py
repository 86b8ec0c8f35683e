"""Files that are never lost: outputs claimed before the work, staged privately, committed by rename.

Every file gisif writes goes through this module (the base layer, under every other one):

- ``claim(paths)`` holds an ``flock`` on ``.NAME.claim`` beside each output while it is computed and written.
  The kernel releases it when the holder exits, however it exits (SIGKILL included), on any process, pid
  namespace or container that shares the file system; so a claim is never judged by a process id, and a
  dead run's claim is simply free. A claim refuses an output that exists (unless ``force``), that is not a
  regular file (a folder, a device such as ``/dev/null``, a FIFO), or that is one of the run's inputs.
- ``staged(targets)`` yields temporary paths inside a private folder (mode 0700, ``.NAME.RANDOM.stage``)
  beside the targets and renames them onto the targets when the block succeeds. The last target is the
  set's *manifest*: an existing one is removed before anything is renamed and the new one is renamed last,
  so a reader sees the old set, the new set, or a set without its manifest (incomplete), never a mix. Ctrl-C and
  SIGTERM are held back while the files are renamed (``gisif.system.signals_deferred``, main thread), so only a
  SIGKILL or a crash of the machine can leave a set without its manifest.
  gisif's own writers open their temporaries once with ``O_CREAT | O_EXCL | O_NOFOLLOW``, so nothing is
  written through a planted link, and nothing is ever chmod-ed by name: files get ``0o666 & ~umask``.
- While a claim is held, ``.NAME.*.stage`` folders of the claimed names can only be dead runs' and are removed.

It imports no numpy (the command line claims its outputs before it loads anything numerical); arrays are written and
read by ``gisif.npz``.
"""

from __future__ import annotations

import contextlib
import contextvars
import errno
import glob
import hashlib
import json
import math
import os
import shutil
import signal
import socket
import stat
import sys
import tempfile
import time
import warnings
from collections.abc import Iterable
from pathlib import Path

from .errors import GisifWarning, OutputExistsError, ShapeFileError, named
from .system import signals_deferred

#: The claims the running code holds, as (lock file, ``force``) pairs: a context variable (each thread has its own, as
#: ``decimal`` keeps its context), so that code inside a claim may take it again and a claim taken again keeps the
#: first one's ``force``. Its values are immutable tuples, set and reset by ``_locked`` only.
HELD_CLAIMS: contextvars.ContextVar[tuple[tuple[Path, bool], ...]] = contextvars.ContextVar("HELD_CLAIMS", default=())
#: ``flock`` not supported by the file system (some network and FUSE mounts): claims are then not enforced.
_NO_LOCKS = {errno.ENOLCK, errno.EOPNOTSUPP, errno.ENOSYS, errno.EINVAL}


def lock_path(target: Path) -> Path:
    """The lock file of an output: ``.NAME.claim`` beside it.

    Examples
    --------
    >>> lock_path(Path("out/star.npz")).as_posix()
    'out/.star.npz.claim'
    """
    return target.with_name(f".{target.name}.claim")


@contextlib.contextmanager
def claim(paths: Iterable[str | os.PathLike], force: bool = False, inputs: Iterable[str | os.PathLike] = ()):
    """Hold an exclusive claim on output files while they are computed and written.

    Take it before the long computation, so that a second run fails at once instead of
    overwriting. A thread that already holds the claim of a path may take it again.

    Parameters
    ----------
    paths : output files
    force : bool
        Allow outputs that exist (they are replaced when the result is committed).
    inputs : files the run reads; an output that is one of them is refused even with ``force``.

    Raises
    ------
    OutputExistsError
        Another run holds a claim on one of the outputs, an output exists and ``force`` is false,
        an output is not a regular file, is an input, or its folder is a file. Nothing is written.

    Examples
    --------
    >>> d = Path(tempfile.mkdtemp())
    >>> with claim([d / "a.npz"]):
    ...     sorted(p.name for p in d.iterdir())
    ['.a.npz.claim']
    >>> list(d.iterdir())
    []
    """
    targets = [Path(p) for p in dict.fromkeys(Path(p) for p in paths)]
    sources = [Path(p) for p in inputs]
    for target in targets:
        check_target(target, force, sources)
    with contextlib.ExitStack() as stack:
        for target in sorted(targets):
            if stack.enter_context(_locked(target, force)):
                _remove_dead_stages(target)
        for target in targets:  # again: another run may have finished writing it while we waited for the lock
            check_target(target, force, sources)
        yield targets


def check_target(target: Path, force: bool = False, inputs: Iterable[Path] = ()) -> None:
    """Raise ``OutputExistsError`` unless ``target`` may be written (see ``claim``).

    Examples
    --------
    >>> check_target(Path("/dev/null"), force=True)
    Traceback (most recent call last):
    ...
    gisif.errors.OutputExistsError: /dev/null is not a regular file (a device, FIFO or socket); write to a file
    """
    folder = target.parent
    if folder.exists() and not folder.is_dir():
        raise OutputExistsError(f"{folder} exists and is not a folder; pass another output path")
    if not os.path.lexists(target):
        return
    if any(_same_file(target, source) for source in inputs):
        raise OutputExistsError(f"{target} is an input of this run; write the output to another file")
    if target.is_dir() and not target.is_symlink():
        raise OutputExistsError(f"{target} exists and is a folder; pass a file name")
    if target.exists() and not target.is_file():
        raise OutputExistsError(f"{target} is not a regular file (a device, FIFO or socket); write to a file")
    if not force:
        raise OutputExistsError(f"{target} exists; pass {named('force', True)} to overwrite, or another path")


def _same_file(a: Path, b: Path) -> bool:
    try:
        return os.path.samefile(a, b)
    except OSError:
        return False


def held_force(target: Path) -> bool | None:
    """The ``force`` of the claim the running code holds on ``target`` (None where it holds none)."""
    path = lock_path(Path(target))
    return next((force for held, force in HELD_CLAIMS.get() if held == path), None)


def may_replace(target: Path) -> bool:
    """Whether the running code's claim on ``target`` allows replacing an existing file (it was taken with
    ``force``; True without a claim)."""
    force = held_force(target)
    return True if force is None else force


@contextlib.contextmanager
def _locked(target: Path, force: bool):
    """Hold the lock of ``target``; yields True when it was taken now (False: the running code held it already)."""
    if held_force(target) is not None:
        yield False
        return
    path = lock_path(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd = _acquire(path, target)
    token = HELD_CLAIMS.set((*HELD_CLAIMS.get(), (path, force)))
    try:
        yield True
    finally:
        HELD_CLAIMS.reset(token)
        with contextlib.suppress(OSError):
            path.unlink()
        if fd is not None:
            os.close(fd)


def _acquire(path: Path, target: Path) -> int | None:
    """An open descriptor of ``path`` holding its exclusive ``flock`` (None where the file system has no locks)."""
    import fcntl

    while True:
        fd = _open_claim(path, target)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.pread(fd, 200, 0).decode(errors="replace").strip()
            os.close(fd)
            raise OutputExistsError(f"{target} is being written by another gisif run ({holder or 'starting'}); "
                                    "wait for it or choose another output") from None
        except OSError as exc:
            os.close(fd)
            if exc.errno not in _NO_LOCKS:
                raise
            warnings.warn(f"{target.parent} does not support file locks; a concurrent run on the same outputs is "
                          "not detected", GisifWarning, stacklevel=4)
            return None
        if _still_named(fd, path):
            os.ftruncate(fd, 0)
            os.pwrite(fd, f"pid {os.getpid()} on {socket.gethostname()}, since {time.strftime('%H:%M:%S')}"
                      .encode(), 0)
            return fd
        os.close(fd)  # its holder removed it just before we locked it: take the file that is there now


def _open_claim(path: Path, target: Path) -> int:
    """``path`` opened for its lock: created new (``O_EXCL``), or a dead or running run's claim that is a plain
    file of one name; a link of any kind, a special file or a folder there is refused, and nothing is written."""
    flags = os.O_RDWR | os.O_NOFOLLOW | os.O_CLOEXEC | os.O_NONBLOCK
    try:
        return os.open(path, flags | os.O_CREAT | os.O_EXCL, 0o666)
    except FileExistsError:
        pass
    try:
        fd = os.open(path, flags)
    except FileNotFoundError:  # its holder released it meanwhile
        return _open_claim(path, target)
    except OSError as exc:
        what = {errno.ELOOP: "a symbolic link", errno.EISDIR: "a folder"}.get(exc.errno, "a special file")
        raise _foreign_claim(path, target, what) from None
    info = os.fstat(fd)
    if not stat.S_ISREG(info.st_mode) or info.st_nlink != 1:
        os.close(fd)
        raise _foreign_claim(path, target, "a special file" if not stat.S_ISREG(info.st_mode)
                             else f"a hard link ({info.st_nlink} names)")
    return fd


def _foreign_claim(path: Path, target: Path, what: str) -> OutputExistsError:
    return OutputExistsError(f"{path}, the claim file of {target}, is {what}, not one gisif made; nothing was "
                             "written: remove it and run again")


def _still_named(fd: int, path: Path) -> bool:
    """Whether ``path`` still names the file open as ``fd``."""
    try:
        named = os.stat(path, follow_symlinks=False)
    except FileNotFoundError:
        return False
    held = os.fstat(fd)
    return (named.st_dev, named.st_ino) == (held.st_dev, held.st_ino)


def _remove_dead_stages(target: Path) -> None:
    """Remove stage folders named after ``target``: while its claim is held, only dead runs can have left them."""
    for stage in target.parent.glob(f".{glob.escape(target.name)}.*.stage"):
        if stage.is_dir() and not stage.is_symlink():
            shutil.rmtree(stage, ignore_errors=True)


@contextlib.contextmanager
def staged(targets: Iterable[str | os.PathLike]):
    """Temporary paths for ``targets``, renamed onto them when the block succeeds; the last one last.

    The targets are claimed (``claim`` with ``force=True``, unless this thread claimed them
    already: then that claim's ``force`` decides whether a file that appeared meanwhile may be
    replaced) while they are staged. On an error nothing is renamed and the temporaries are removed. Before
    anything is renamed the
    last target (the set's manifest) is removed when it exists, so an interrupted commit leaves a
    set without its manifest, never old and new files side by side; SIGINT and SIGTERM wait until the renames
    are done (in the main thread), so only a SIGKILL can interrupt them.

    Examples
    --------
    >>> d = Path(tempfile.mkdtemp())
    >>> with staged([d / "a.txt", d / "b.txt"]) as (a, b):
    ...     _ = a.write_text("1"); _ = b.write_text("2")
    >>> sorted(p.name for p in d.iterdir())
    ['a.txt', 'b.txt']
    """
    targets = [Path(t) for t in dict.fromkeys(Path(t) for t in targets)]
    with claim(targets, force=True), contextlib.ExitStack() as stack:
        stages: dict[Path, Path] = {}
        for target in targets:
            if target.parent not in stages:
                stages[target.parent] = Path(tempfile.mkdtemp(dir=target.parent, prefix=f".{target.name}.",
                                                              suffix=".stage"))
                stack.callback(shutil.rmtree, stages[target.parent], True)
        temporaries = [stages[target.parent] / target.name for target in targets]
        yield temporaries
        _commit(list(zip(temporaries, targets)))


def _commit(pairs: list[tuple[Path, Path]]) -> None:
    missing = [str(target) for tmp, target in pairs if not tmp.is_file() or tmp.is_symlink()]
    if missing:
        raise OutputExistsError(f"{missing[0]} was not written (its temporary file is missing); nothing was replaced")
    for _, target in pairs:  # a folder or device put in the way, or a file created without force, during the run
        check_target(target, force=may_replace(target))
    manifest = pairs[-1][1]
    with signals_deferred((signal.SIGINT, signal.SIGTERM)):
        if len(pairs) > 1 and os.path.lexists(manifest):
            manifest.unlink()
        for tmp, target in pairs:
            os.replace(tmp, target)


def create(path: str | os.PathLike):
    """A new binary file opened for writing, refused if the name exists or is a link (``O_EXCL | O_NOFOLLOW``).

    Examples
    --------
    >>> p = Path(tempfile.mkdtemp()) / "x.bin"
    >>> with create(p) as fh:
    ...     fh.write(b"abc")
    3
    """
    flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW | os.O_CLOEXEC
    return os.fdopen(os.open(path, flags, 0o666), "wb")


def write_bytes(path: str | os.PathLike, data: bytes) -> None:
    """Write ``data`` to a new file (``create``): inside ``staged``, a temporary path."""
    with create(path) as fh:
        fh.write(data)


def write_text(path: str | os.PathLike, text: str) -> None:
    """Write ``text`` (UTF-8) to a new file (``create``)."""
    write_bytes(path, text.encode())


def to_json(data: dict) -> str:
    """Indented, valid JSON text: numpy scalars and arrays become plain numbers and lists, NaN and ±inf ``null``.

    Examples
    --------
    >>> import numpy as np
    >>> to_json({"a": float("nan"), "b": np.array([1.0, np.inf]), "c": np.int64(3)}).split()
    ['{', '"a":', 'null,', '"b":', '[', '1.0,', 'null', '],', '"c":', '3', '}']
    """
    return json.dumps(_finite(data), indent=2, allow_nan=False, default=_json_default) + "\n"


def _finite(obj):
    """``obj`` with every non-finite float replaced by None (JSON has no NaN)."""
    if isinstance(obj, dict):
        return {key: _finite(value) for key, value in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_finite(value) for value in obj]
    if _is_numpy(obj):
        return _finite(obj.tolist())
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def _is_numpy(obj) -> bool:
    """Whether ``obj`` is a numpy array or scalar (told without importing numpy: none exists before it is)."""
    numpy = sys.modules.get("numpy")
    return numpy is not None and isinstance(obj, (numpy.ndarray, numpy.generic))


def _json_default(obj):
    if _is_numpy(obj):
        return obj.tolist()
    if isinstance(obj, os.PathLike):
        return os.fspath(obj)
    raise TypeError(f"not JSON serializable: {type(obj).__name__}")


def write_json(path: str | os.PathLike, data: dict) -> None:
    """Write ``data`` as indented JSON (``to_json``), staged and renamed.

    Examples
    --------
    >>> path = Path(tempfile.mkdtemp()) / "a.json"
    >>> write_json(path, {"k": 3})
    >>> json.loads(path.read_text())
    {'k': 3}
    """
    with staged([path]) as (tmp,):
        write_text(tmp, to_json(data))


def read_json(path: str | os.PathLike, max_bytes: int = 64 * 2**20) -> dict:
    """A JSON object read from ``path``; ``ShapeFileError`` if it is larger than ``max_bytes``, not JSON or not
    an object.

    Examples
    --------
    >>> path = Path(tempfile.mkdtemp()) / "a.json"
    >>> _ = path.write_text("[]")
    >>> read_json(path)
    Traceback (most recent call last):
    ...
    gisif.errors.ShapeFileError: ...a.json: expected a JSON object, found list
    """
    path = Path(path)
    try:
        with open(path, "rb") as fh:
            if os.fstat(fh.fileno()).st_size > max_bytes:
                raise ShapeFileError(f"{path}: larger than {max_bytes >> 20} MiB; not a gisif JSON file")
            data = json.loads(fh.read())
    except (OSError, ValueError) as exc:
        raise ShapeFileError(f"{path}: not readable as JSON ({type(exc).__name__}: {exc})") from exc
    if not isinstance(data, dict):
        raise ShapeFileError(f"{path}: expected a JSON object, found {type(data).__name__}")
    return data


def file_sha256(path: str | os.PathLike) -> str:
    """Hex SHA-256 of a file's bytes (recorded with results, so a result names the exact input).

    Examples
    --------
    >>> p = Path(tempfile.mkdtemp()) / "empty"
    >>> p.write_bytes(b"")
    0
    >>> file_sha256(p)[:16]
    'e3b0c44298fc1c14'
    """
    digest = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()
