"""Atomic, pickle-free file writing and reading shared by every layer.

Why: a crash or Ctrl-C must never leave a half-written file that a later run
mistakes for a complete one. Every write goes to a temporary name in the same
folder, is flushed and fsynced, then renamed over the target (``os.replace`` is
atomic on POSIX). Folders (checkpoints) are written the same way: fill a
temporary sibling folder, then rename it into place.

Arrays are stored as ``.npz`` and always read with ``allow_pickle=False``.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import shutil
import tempfile
import zipfile
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from motorsynergy.errors import MotorsynergyError

__all__ = [
    "atomic_directory",
    "atomic_write_bytes",
    "atomic_write_json",
    "atomic_write_text",
    "load_npz",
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


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically (temporary file in the same folder, fsync, rename)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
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
    missing = [name for name in required if name not in arrays]
    if missing:
        raise MotorsynergyError(
            f"missing arrays {missing}; found {sorted(arrays)}",
            where=str(path),
            fix="delete it and re-create it with this version of motorsynergy",
        )
    return arrays


@contextlib.contextmanager
def atomic_directory(path: str | os.PathLike[str], *, overwrite: bool = True) -> Iterator[Path]:
    """Yield a temporary sibling folder; on success rename it to ``path``, on error delete it.

    A reader therefore sees either the old complete folder or the new complete one,
    never a partial one.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent))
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
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
