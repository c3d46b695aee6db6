"""Reading reference ``.npy`` files without trusting them (docs/reference.md, 'Reference file names').

The reference stored ragged episode lists and its reward dictionaries as numpy object arrays, i.e.
pickles inside ``.npy``. Unpickling runs whatever the file names, so these files are read with a
**restricted unpickler** that resolves only what numpy's own object-array pickles need
(``numpy.ndarray`` reconstruction, ``numpy.dtype``, numpy scalars) plus ``collections.OrderedDict``;
lists, dicts, tuples, strings and numbers are pickle opcodes and need nothing. Any other global
(``os.system``, ``builtins.eval``, ``subprocess.Popen``, ...) is refused *before* it is called, with
an error naming the file. The result is then checked to be plain data. Non-object arrays are read with
``allow_pickle=False``.
"""

from __future__ import annotations

import collections
import os
import pickle
from pathlib import Path
from typing import Any, BinaryIO

import numpy as np
from numpy.lib import format as npy_format

from motorsynergy.errors import MotorsynergyError

__all__ = ["check_plain", "read_npy"]


def _reconstruct(subtype: Any, shape: Any, dtype: Any) -> np.ndarray:
    if subtype is not np.ndarray:
        raise pickle.UnpicklingError(f"array reconstruction of {subtype!r} refused (only numpy.ndarray)")
    return np.ndarray.__new__(np.ndarray, shape, dtype)


def _scalar(dtype: Any, data: Any = None) -> Any:
    if not isinstance(dtype, np.dtype):
        raise pickle.UnpicklingError(f"numpy scalar with dtype {dtype!r} refused")
    if dtype.hasobject:
        return data
    return np.frombuffer(data, dtype=dtype, count=1)[0]


_ALLOWED: dict[tuple[str, str], Any] = {
    ("collections", "OrderedDict"): collections.OrderedDict,
    ("numpy", "ndarray"): np.ndarray,
    ("numpy", "dtype"): np.dtype,
    ("numpy.core.multiarray", "_reconstruct"): _reconstruct,
    ("numpy._core.multiarray", "_reconstruct"): _reconstruct,
    ("numpy.core.multiarray", "scalar"): _scalar,
    ("numpy._core.multiarray", "scalar"): _scalar,
}


class _RestrictedUnpickler(pickle.Unpickler):
    def find_class(self, module: str, name: str) -> Any:
        try:
            return _ALLOWED[(module, name)]
        except KeyError:
            raise pickle.UnpicklingError(
                f"the pickle refers to {module}.{name}, which is not plain data"
            ) from None

    def persistent_load(self, pid: Any) -> Any:
        raise pickle.UnpicklingError("persistent ids are not plain data")


#: Deepest nesting and most container items :func:`check_plain` walks before refusing the data.
MAX_DEPTH = 50
MAX_ITEMS = 10_000_000


def check_plain(value: Any, where: str) -> None:
    """Raise unless ``value`` is plain data: dict/list/tuple/str/bytes/int/float/bool/None and numeric
    numpy scalars/arrays (object arrays of plain data included).

    The work is bounded: each container is visited once (a pickle can share one list many times,
    ``x = [x, x]`` nested 40 deep names 2**40 paths in 700 bytes), nesting deeper than
    :data:`MAX_DEPTH` or more than :data:`MAX_ITEMS` items in all are refused.
    """
    seen: set[int] = set()
    budget = [MAX_ITEMS]

    def walk(item: Any, depth: int) -> None:
        if item is None or isinstance(item, bool | int | float | str | bytes):
            return
        if isinstance(item, np.generic):
            if item.dtype.kind in "biufc":
                return
            raise _not_plain(item, where)
        if isinstance(item, np.ndarray) and item.dtype.kind in "biufcSU":
            return
        if not isinstance(item, np.ndarray | dict | list | tuple) or (
            isinstance(item, np.ndarray) and item.dtype != object
        ):
            raise _not_plain(item, where)
        if id(item) in seen:
            return
        seen.add(id(item))
        if depth >= MAX_DEPTH:
            raise MotorsynergyError(f"data nested more than {MAX_DEPTH} levels deep", where=where,
                                    fix="store flat data")
        children = (
            [x for kv in item.items() for x in kv] if isinstance(item, dict) else
            list(item.flat) if isinstance(item, np.ndarray) else item
        )
        budget[0] -= len(children)
        if budget[0] < 0:
            raise MotorsynergyError(f"data holds more than {MAX_ITEMS} items", where=where,
                                    fix="store the data as plain numeric arrays")
        for child in children:
            walk(child, depth + 1)

    walk(value, 0)


def _not_plain(value: Any, where: str) -> MotorsynergyError:
    return MotorsynergyError(
        f"holds a {type(value).__module__}.{type(value).__name__}, which is not plain data",
        where=where,
        fix="re-export the data as plain arrays and dicts",
    )


def _read_header(handle: BinaryIO, path: Path) -> tuple[tuple[int, ...], bool, np.dtype]:
    """Shape, order and dtype from the header, through numpy's public readers (formats 1.0 and 2.0)."""
    try:
        version = npy_format.read_magic(handle)
    except (ValueError, OSError, EOFError) as exc:
        raise MotorsynergyError(
            f"not a .npy file ({exc})", where=str(path), fix="check that the file is a numpy .npy array file"
        ) from exc
    readers = {(1, 0): npy_format.read_array_header_1_0, (2, 0): npy_format.read_array_header_2_0}
    if version not in readers:
        raise MotorsynergyError(
            f".npy format version {version[0]}.{version[1]} is not supported (only 1.0 and 2.0 are read)",
            where=str(path),
            fix="re-save the array with numpy.save from a plain numeric array (writes format 1.0)",
        )
    try:
        return readers[version](handle)
    except (ValueError, SyntaxError, TypeError, KeyError, OSError, EOFError) as exc:
        raise MotorsynergyError(
            f"malformed .npy header ({type(exc).__name__}: {exc})",
            where=str(path),
            fix="the file is damaged or not written by numpy; copy it again from the reference data",
        ) from exc


def read_npy(path: str | os.PathLike[str], *, allow_objects: bool = False) -> Any:
    """Read a ``.npy`` file safely.

    Numeric arrays are read with ``allow_pickle=False``. Object arrays (pickled) are read only with
    ``allow_objects=True``, through the restricted unpickler, and must hold plain data.

    Raises
    ------
    MotorsynergyError
        Naming the file, when it is missing, not a ``.npy`` file, truncated, or holds anything but plain data.
    """
    path = Path(path)
    if not path.is_file():
        raise MotorsynergyError("file not found", where=str(path), fix="check the folder layout")
    with path.open("rb") as handle:
        shape, _fortran, dtype = _read_header(handle, path)
        if not dtype.hasobject:
            claimed = int(np.prod(shape, dtype=object)) * dtype.itemsize
            present = path.stat().st_size - handle.tell()
            if claimed > present:  # refuse before numpy tries to allocate what the header claims
                raise MotorsynergyError(
                    f"the header claims {claimed:,} bytes of data, the file holds {present:,}",
                    where=str(path), fix="the file is truncated or its header damaged: copy it again")
            handle.seek(0)
            try:
                return np.load(handle, allow_pickle=False)
            except (ValueError, OSError, EOFError) as exc:
                raise MotorsynergyError(
                    f"truncated or corrupt .npy file ({exc})", where=str(path), fix="copy the file again"
                ) from exc
        if not allow_objects:
            raise MotorsynergyError(
                "holds a pickled object array, which is not accepted here",
                where=str(path),
                fix="store a plain numeric array (e.g. np.save(path, np.asarray(x, dtype=float)))",
            )
        try:
            value = _RestrictedUnpickler(handle).load()
        except pickle.UnpicklingError as exc:
            raise MotorsynergyError(
                f"refused to unpickle: {exc}",
                where=str(path),
                fix="only plain data (dicts, lists, numbers, strings, numpy arrays) is read; re-export the file",
            ) from exc
        except (EOFError, ValueError, TypeError, AttributeError, IndexError, KeyError, MemoryError) as exc:
            raise MotorsynergyError(
                f"corrupt pickled object array ({type(exc).__name__}: {exc})",
                where=str(path),
                fix="copy the file again from the reference data",
            ) from exc
    check_plain(value, str(path))
    return value
