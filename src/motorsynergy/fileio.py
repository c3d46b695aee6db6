"""Atomic, pickle-free file writing and reading shared by every layer.

Why: a crash or Ctrl-C must never leave a half-written file that a later run
mistakes for a complete one. Every write goes to a temporary name in the same
folder, is flushed and fsynced, then renamed over the target (``os.replace`` is
atomic on POSIX). Folders (checkpoints) are written the same way: fill a
temporary sibling folder, then rename it into place.

Files and folders get the permissions any other tool's would: ``0666`` / ``0777`` less the
process umask (a temporary file is created ``0600`` and is widened before the rename), so
colleagues and dashboards can read results when the umask allows it.

A failed write (full disk, read-only folder, a file where a folder should be) raises
:class:`MotorsynergyError` naming the path and the fix, never a raw ``OSError``.

Folders that one process writes at a time (a run folder, an experiment's summary) are guarded
by :func:`folder_lock`: an OS-level ``flock`` on ``<folder>/.motorsynergy.lock``, released by the
kernel when the holder exits or dies, so a stale lock can never block.

Arrays are stored as ``.npz`` and always read with ``allow_pickle=False``.
"""

from __future__ import annotations

import contextlib
import errno
import io
import json
import os
import shutil
import socket
import tempfile
import zipfile
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from motorsynergy.errors import MotorsynergyError, require_names

__all__ = [
    "LOCK_NAME",
    "atomic_directory",
    "atomic_write_bytes",
    "atomic_write_json",
    "atomic_write_text",
    "current_umask",
    "folder_lock",
    "load_npz",
    "make_dirs",
    "os_error",
    "read_json",
    "save_npz",
]


def _fsync_dir(path: Path) -> None:
    with contextlib.suppress(OSError):
        fd = os.open(path, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


def current_umask() -> int:
    """The process umask, read without changing it where the OS allows (Linux ``/proc``)."""
    with contextlib.suppress(OSError, ValueError):
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("Umask:"):
                return int(line.split()[1], 8)
    old = os.umask(0o022)
    os.umask(old)
    return old


def os_error(exc: OSError, path: str | os.PathLike[str], doing: str = "write") -> MotorsynergyError:
    """A :class:`MotorsynergyError` for a failed file operation, with a fix that fits its cause."""
    code = exc.errno
    if code in (errno.ENOSPC, getattr(errno, "EDQUOT", -1)):
        what, fix = "the disk is full", ("free disk space, then run the same command again "
                                         "(complete files and checkpoints are kept)")
    elif code in (errno.EACCES, errno.EPERM, errno.EROFS):
        what, fix = "the folder is not writable", "fix its permissions, or write to another --results folder"
    elif code in (errno.ENOTDIR, errno.EEXIST):
        what, fix = "a file stands where a folder is needed", "point --results (or the path) at a folder"
    else:
        what, fix = exc.strerror or type(exc).__name__, "check the path and the disk"
    return MotorsynergyError(f"cannot {doing}: {what} ({exc.strerror or exc})", where=str(path), fix=fix)


def make_dirs(path: str | os.PathLike[str]) -> Path:
    """``mkdir -p`` with an error naming the path (a file in the way, no permission, full disk)."""
    path = Path(path)
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise os_error(exc, path, "create the folder") from exc
    if not path.is_dir():
        raise os_error(OSError(errno.ENOTDIR, "not a directory"), path, "create the folder")
    return path


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically (temporary file in the same folder, fsync, rename).

    The file gets mode ``0666 & ~umask`` like any ``open(path, "w")``; a failure raises
    :class:`MotorsynergyError` and leaves the previous file (if any) untouched.
    """
    path = Path(path)
    make_dirs(path.parent)
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    except OSError as exc:
        raise os_error(exc, path) from exc
    try:
        with os.fdopen(fd, "wb") as handle:
            os.fchmod(handle.fileno(), 0o666 & ~current_umask())
            handle.write(data)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, path)
    except BaseException as exc:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        if isinstance(exc, OSError):
            raise os_error(exc, path) from exc
        raise
    _fsync_dir(path.parent)
    return path


def atomic_write_text(path: str | os.PathLike[str], text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    return atomic_write_bytes(path, text.encode("utf-8"))


def _json_default(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, Path):
        return str(value)
    raise TypeError(f"cannot store {type(value).__name__} in JSON")


def atomic_write_json(path: str | os.PathLike[str], obj: Any) -> Path:
    """Write ``obj`` as indented JSON atomically (numpy scalars and arrays become plain numbers/lists)."""
    return atomic_write_text(path, json.dumps(obj, indent=2, sort_keys=True, default=_json_default) + "\n")


def read_json(path: str | os.PathLike[str]) -> Any:
    """Read a JSON file with an error that names the file when it is missing or corrupt."""
    path = Path(path)
    if not path.is_file():
        raise MotorsynergyError("file not found", where=str(path), fix="check the path or re-create the run")
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise MotorsynergyError(
            f"not valid JSON ({exc})", where=str(path), fix="delete the file and re-create it"
        ) from exc


def save_npz(path: str | os.PathLike[str], arrays: Mapping[str, np.ndarray], *, compress: bool = True) -> Path:
    """Save named arrays as ``.npz`` atomically. Object arrays are refused (they would need pickle)."""
    for name, value in arrays.items():
        if np.asarray(value).dtype == object:
            raise MotorsynergyError(
                f"array {name!r} has dtype object, which .npz can only store with pickle",
                where=str(path),
                fix="store ragged data as a padded array plus a lengths array",
            )
    buffer = io.BytesIO()
    (np.savez_compressed if compress else np.savez)(buffer, **{k: np.asarray(v) for k, v in arrays.items()})
    return atomic_write_bytes(path, buffer.getvalue())


def load_npz(path: str | os.PathLike[str], *, required: tuple[str, ...] = ()) -> dict[str, np.ndarray]:
    """Load every array of an ``.npz`` file into memory, never unpickling.

    Raises :class:`MotorsynergyError` naming the file when it is missing, truncated, corrupt,
    holds pickled objects, or lacks one of the ``required`` keys.
    """
    path = Path(path)
    if not path.is_file():
        raise MotorsynergyError("file not found", where=str(path), fix="check the path or re-create it")
    if not zipfile.is_zipfile(path):
        raise MotorsynergyError(
            "truncated or corrupt .npz file (not a zip archive)",
            where=str(path),
            fix="delete it and re-create it",
        )
    try:
        with np.load(path, allow_pickle=False) as archive:
            arrays = {name: archive[name] for name in archive.files}
    except ValueError as exc:  # object arrays need pickle
        raise MotorsynergyError(
            f"holds pickled objects, which are never loaded ({exc})",
            where=str(path),
            fix="re-create the file with motorsynergy",
        ) from exc
    except (OSError, zipfile.BadZipFile, EOFError, KeyError) as exc:
        raise MotorsynergyError(
            f"truncated or corrupt .npz file ({exc})", where=str(path), fix="delete it and re-create it"
        ) from exc
    require_names(required, sorted(arrays), kind="arrays", where=str(path),
                  fix="delete it and re-create it with this version of motorsynergy")
    return arrays


@contextlib.contextmanager
def atomic_directory(path: str | os.PathLike[str], *, overwrite: bool = True) -> Iterator[Path]:
    """Yield a temporary sibling folder; on success rename it to ``path``, on error delete it.

    A reader therefore sees either the old complete folder or the new complete one,
    never a partial one.
    """
    path = Path(path)
    make_dirs(path.parent)
    try:
        tmp = Path(tempfile.mkdtemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent))
        os.chmod(tmp, 0o777 & ~current_umask())
    except OSError as exc:
        raise os_error(exc, path) from exc
    try:
        yield tmp
        _fsync_dir(tmp)
        if path.exists():
            if not overwrite:
                raise MotorsynergyError("already exists", where=str(path), fix="remove it or pick another name")
            old = path.with_name(f".{path.name}.old")
            if old.exists():
                shutil.rmtree(old)
            os.replace(path, old)
            os.replace(tmp, path)
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.replace(tmp, path)
        _fsync_dir(path.parent)
    except BaseException as exc:
        shutil.rmtree(tmp, ignore_errors=True)
        if isinstance(exc, OSError):
            raise os_error(exc, path) from exc
        raise


# -- locks ---------------------------------------------------------------------------------------

#: Name of the lock file inside a locked folder (its content stays empty; the lock is the ``flock``).
LOCK_NAME = ".motorsynergy.lock"

_HELD: dict[str, list[int]] = {}  # real path of a lock file this process holds -> [fd, depth]


def _lock_holder(lock: Path) -> str:
    """Who holds ``lock``: pid, host and command line from ``/proc/locks`` (Linux), else a generic phrase."""
    with contextlib.suppress(OSError, ValueError):
        st = os.stat(lock)
        dev = f"{os.major(st.st_dev):02x}:{os.minor(st.st_dev):02x}:{st.st_ino}"
        for line in Path("/proc/locks").read_text().splitlines():
            fields = line.split()
            if "->" in fields or len(fields) < 6 or fields[1] != "FLOCK":
                continue
            if fields[5] == dev:
                pid = int(fields[4])
                try:
                    command = Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode()
                except OSError:
                    command = "?"
                command = " ".join(command.split())  # one line
                command = command if len(command) <= 200 else command[:197] + "..."
                return f"pid {pid} on host {socket.gethostname()} ({command})"
    return "another process"


@contextlib.contextmanager
def folder_lock(folder: str | os.PathLike[str], *, what: str = "this folder") -> Iterator[Path]:
    """Hold an exclusive OS lock on ``folder`` (created if needed) for the ``with`` block.

    The lock is ``flock(LOCK_EX | LOCK_NB)`` on ``<folder>/.motorsynergy.lock``: a second process
    fails at once with a :class:`MotorsynergyError` naming the holder (pid, host, command) and the
    lock file; the kernel releases the lock when the holder exits or is killed, so no lock is ever
    stale. Re-entrant within one process (the pipeline locks an experiment, then its run folders).
    Yields the lock file's path. On systems without ``fcntl`` (Windows) nothing is locked.
    """
    folder = make_dirs(folder)
    lock = folder / LOCK_NAME
    key = os.path.realpath(lock)
    if key in _HELD:
        _HELD[key][1] += 1
        try:
            yield lock
        finally:
            _HELD[key][1] -= 1
        return
    try:
        import fcntl
    except ImportError:  # pragma: no cover - Windows
        yield lock
        return
    try:
        fd = os.open(lock, os.O_RDWR | os.O_CREAT, 0o666)
    except OSError as exc:
        raise os_error(exc, lock, "create the lock file") from exc
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError as exc:
        holder = _lock_holder(lock)
        os.close(fd)
        if exc.errno not in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
            raise os_error(exc, lock, "lock the folder") from exc
        raise MotorsynergyError(
            f"{what} is being written by {holder}",
            where=str(lock),
            fix="wait until that command has finished (or stop it), then run this one again; "
            "two commands must not write the same run or experiment at once",
        ) from None
    _HELD[key] = [fd, 1]
    try:
        yield lock
    finally:
        _HELD[key][1] -= 1
        if _HELD[key][1] == 0:
            del _HELD[key]
            os.close(fd)  # closing the last descriptor releases the flock
