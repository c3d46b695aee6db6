"""Plain CSV tables: written atomically, floats written round-trip exact (``repr``), read back as floats."""

from __future__ import annotations

import csv
import io
import math
import os
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

from motorsynergy.errors import MotorsynergyError, require_names
from motorsynergy.fileio import atomic_write_text

__all__ = ["format_value", "read_csv", "write_csv"]


def format_value(value: Any) -> str:
    """``repr`` for floats (shortest round-trip form, ``nan``/``inf`` spelled out), ``str`` otherwise.

    ``np.float64`` is a ``float`` whose repr is ``np.float64(0.5)`` under numpy 2: it is written as ``0.5``.
    """
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        return repr(float(value))
    if hasattr(value, "item"):  # numpy scalar
        return format_value(value.item())
    return str(value)


def write_csv(path: str | os.PathLike[str], header: Sequence[str], rows: Iterable[Mapping[str, Any]]) -> Path:
    """Write ``rows`` (dicts keyed by ``header``) as CSV, atomically."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(header)
    for row in rows:
        writer.writerow([format_value(row[name]) for name in header])
    return atomic_write_text(path, buffer.getvalue())


def read_csv(path: str | os.PathLike[str], required: Sequence[str] = ()) -> list[dict[str, str]]:
    """Read a CSV with a header into a list of dicts of strings; missing columns raise naming the file."""
    path = Path(path)
    if not path.is_file():
        raise MotorsynergyError("file not found", where=str(path), fix="run `motorsynergy analyze` first")
    with path.open(newline="", encoding="utf-8") as handle:
        reader = csv.DictReader(handle)
        rows = list(reader)
        fields = reader.fieldnames or []
    require_names(required, fields, kind="columns", where=str(path),
                  fix="re-create it with `motorsynergy analyze`")
    return rows
