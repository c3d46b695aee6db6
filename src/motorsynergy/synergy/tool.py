"""The synergy tool for any data: load an (episodes, time, channels) recording, decompose, tabulate.

Works on EMG, motion capture or action data with no training. Accepted files:

* ``.npy`` -- a numeric array (n_episodes, n_steps, n_channels), or (n_steps, n_channels) for a single
  episode; read with ``allow_pickle=False``.
* ``.npz`` -- a motorsynergy rollout file (``applied_actions``/``actions`` + ``lengths``; unequal
  episodes are end-aligned to the shortest, docs/reference.md, 'Unequal episode lengths'), or an archive holding
  one array (or pick one with ``key``).
* ``.csv`` -- one row per sample, one column per channel, optional header; a column named ``episode``
  splits the rows into episodes (unequal ones are end-aligned); columns named ``time``, ``t``, ``step``
  or ``frame`` are ignored.

:func:`save_synergies` writes W, C and the reconstruction for one k (``synergy --save-synergies``);
:func:`load_synergies` reads such a file back (e.g. to train in synergy space).
"""

from __future__ import annotations

import csv
import os
import zipfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any, Literal

import numpy as np

from motorsynergy.errors import MotorsynergyError
from motorsynergy.fileio import load_npz, save_npz
from motorsynergy.synergy.analysis import analyze_array
from motorsynergy.synergy.decompose import Definition, Method, SynergyDecomposition
from motorsynergy.synergy.preprocess import end_align
from motorsynergy.synergy.safe_npy import read_npy
from motorsynergy.synergy.tables import write_csv

__all__ = [
    "SYNERGY_FILE_KEYS",
    "TOOL_COLUMNS",
    "load_episodes",
    "load_synergies",
    "save_synergies",
    "synergy_of_file",
    "tool_rows",
]

_IGNORED_CSV_COLUMNS = {"time", "t", "step", "frame"}
#: Columns of the tool's CSV: one row per k (numbers only: ``np.genfromtxt`` reads it; the areas are in a
#: file of their own, :func:`area_path`). ``min_channel_vaf`` is the lowest
#: per-channel VAF with k synergies (the per-channel criterion of :mod:`motorsynergy.synergy.criteria`).
TOOL_COLUMNS = ("k", "r2", "vaf", "r2_reference", "min_channel_vaf")
#: Arrays of a ``--save-synergies`` file.
SYNERGY_FILE_KEYS = ("W", "C", "reconstruction", "data", "mean", "vaf", "k", "kind", "method", "split")


def _real(arr: np.ndarray, where: str) -> np.ndarray:
    """``arr`` as float64 if it holds real numbers; strings, complex values and the like are refused (a cast
    would fail with a traceback, or drop the imaginary part without a word)."""
    arr = np.asarray(arr)
    if arr.dtype.kind not in "biuf":
        what = {"c": "complex numbers (the imaginary part would be dropped)", "U": "strings", "S": "bytes"}
        raise MotorsynergyError(f"the data holds {what.get(arr.dtype.kind, f'values of type {arr.dtype}')}, "
                                "not real numbers", where=where,
                                fix="save a real numeric array, e.g. np.save(path, np.asarray(x, dtype=float))")
    return arr.astype(np.float64)


def _as_episodes(arr: np.ndarray, where: str) -> np.ndarray:
    if arr.ndim == 2:
        return arr[None]
    if arr.ndim != 3:
        raise MotorsynergyError(
            f"data must be (n_episodes, n_steps, n_channels) or (n_steps, n_channels), got shape {arr.shape}",
            where=where,
            fix="reshape the array to (episodes, steps, channels)",
        )
    return arr


def _ragged(episodes: list[np.ndarray]) -> np.ndarray:
    lengths = np.array([e.shape[0] for e in episodes])
    padded = np.full((len(episodes), int(lengths.max()), episodes[0].shape[1]), np.nan)
    for i, e in enumerate(episodes):
        padded[i, : e.shape[0]] = e
    return end_align(padded, lengths)


def _load_csv(path: Path) -> np.ndarray:
    with path.open(newline="", encoding="utf-8", errors="strict") as handle:
        try:
            rows = [r for r in csv.reader(handle) if r and any(c.strip() for c in r)]
        except (UnicodeDecodeError, csv.Error) as exc:
            raise MotorsynergyError(
                f"not a text CSV file ({exc})", where=str(path), fix="export the data as comma-separated text"
            ) from exc
    if not rows:
        raise MotorsynergyError("the CSV file is empty", where=str(path), fix="add one row per sample")

    def numeric(row: list[str]) -> bool:
        try:
            [float(c) for c in row]
            return True
        except ValueError:
            return False

    header = None if numeric(rows[0]) else [c.strip().lower() for c in rows[0]]
    body = rows if header is None else rows[1:]
    width = len(rows[0])
    values = []
    for line, row in enumerate(body, start=1 if header is None else 2):
        if len(row) != width:
            raise MotorsynergyError(
                f"line {line} has {len(row)} fields, expected {width}", where=str(path), fix="fix the CSV"
            )
        try:
            values.append([float(c) for c in row])
        except ValueError as exc:
            raise MotorsynergyError(
                f"line {line} is not numeric ({exc})", where=str(path), fix="remove text other than the header"
            ) from exc
    table = np.array(values, dtype=np.float64).reshape(len(values), width)
    names = header or [str(i) for i in range(width)]
    channels = [i for i, n in enumerate(names) if n not in _IGNORED_CSV_COLUMNS and n != "episode"]
    if not channels or table.shape[0] == 0:
        raise MotorsynergyError("the CSV has no data channels or no rows", where=str(path))
    if "episode" not in names:
        return table[None, :, channels]
    ep = table[:, names.index("episode")]
    episodes = [table[ep == e][:, channels] for e in dict.fromkeys(ep.tolist())]
    return _ragged(episodes) if len({e.shape[0] for e in episodes}) > 1 else np.stack(episodes)


def load_episodes(path: str | os.PathLike[str], *, key: str | None = None) -> np.ndarray:
    """Load a recording as a float array (n_episodes, n_steps, n_channels); see the module docstring."""
    path = Path(path)
    where = str(path)
    suffix = path.suffix.lower()
    if suffix == ".npy":
        return _as_episodes(_real(read_npy(path, allow_objects=False), where), where)
    if suffix == ".npz":
        if path.is_file() and not zipfile.is_zipfile(path):
            raise MotorsynergyError(
                "not a .npz file (not a zip archive)", where=where, fix="save the data with numpy.savez"
            )
        arrays = load_npz(path)
        if key is not None:
            if key not in arrays:
                raise MotorsynergyError(f"no array {key!r}; found {sorted(arrays)}", where=where, fix="pick one")
            return _as_episodes(_real(arrays[key], where), where)
        if "actions" in arrays and "lengths" in arrays:  # a motorsynergy rollout file
            data = arrays.get("applied_actions", arrays["actions"]).astype(np.float64)
            data = _as_episodes(data, where)
            return end_align(data, arrays["lengths"])
        if len(arrays) != 1:
            raise MotorsynergyError(
                f"the archive holds {sorted(arrays)}; which one is the data?", where=where, fix="pass --key NAME"
            )
        return _as_episodes(_real(next(iter(arrays.values())), where), where)
    if suffix == ".csv":
        return _load_csv(path)
    raise MotorsynergyError(
        f"unsupported file type {path.suffix!r}", where=where, fix="use a .npy, .npz or .csv file"
    )


#: Columns of an NMF table: for NMF the papers' R² and the chosen definition are the VAF itself, so only
#: what applies is written.
NMF_TOOL_COLUMNS = ("k", "vaf", "min_channel_vaf")


def tool_columns(dec: SynergyDecomposition) -> tuple[str, ...]:
    """:data:`TOOL_COLUMNS` for PCA, :data:`NMF_TOOL_COLUMNS` for NMF."""
    return NMF_TOOL_COLUMNS if dec.method == "nmf" else TOOL_COLUMNS


def tool_rows(dec: SynergyDecomposition, definition: Definition) -> list[dict[str, object]]:
    """Rows of :func:`tool_columns`: R² (``definition``), VAF, the reference R² and the lowest channel VAF
    per k (NMF: VAF and the lowest channel VAF only)."""
    r2, vaf, ref = dec.r2(definition), dec.r2("vaf"), dec.r2("reference")
    low = dec.channel_vaf().min(axis=1)
    return [
        {"k": k, "r2": float(a), "vaf": float(b), "r2_reference": float(c), "min_channel_vaf": float(m)}
        for k, (a, b, c, m) in enumerate(zip(r2, vaf, ref, low, strict=True), start=1)
    ]


def area_row(dec: SynergyDecomposition, definition: Definition) -> dict[str, float]:
    """The areas under the curves of :func:`tool_rows` (section 5 of docs/synergy.md): ``r2`` (the chosen
    definition), ``vaf`` and ``r2_reference`` for PCA; ``vaf`` for NMF."""
    if dec.method == "nmf":
        return {"vaf": dec.area("vaf")}
    return {"r2": dec.area(definition), "vaf": dec.area("vaf"), "r2_reference": dec.area("reference")}


def area_path(table: str | os.PathLike[str]) -> Path:
    """Where the areas of a tool table go: ``x.spatial.pca.synergy.csv`` -> ``x.spatial.pca.area.csv``."""
    table = Path(table)
    stem = table.name.removesuffix(".csv").removesuffix(".synergy")
    return table.with_name(f"{stem}.area.csv")


def save_synergies(
    dec: SynergyDecomposition, path: str | os.PathLike[str], k: int, *, mean: np.ndarray, split: bool = False
) -> Path:
    """Write W, C and the rank-k reconstruction of ``dec`` as an ``.npz`` (keys :data:`SYNERGY_FILE_KEYS`).

    ``W`` and ``C`` have the shapes of :meth:`SynergyDecomposition.factors`; ``reconstruction`` and
    ``data`` (the matrix as decomposed: centred for PCA, raw for NMF) are (episodes, steps, channels);
    ``mean`` is what the centring removed per channel (zeros for NMF), so that ``data + mean`` is the input
    window; ``vaf`` the whole curve; ``kind``, ``method`` strings, ``split`` whether channels were sign-split.
    """
    w, c = dec.factors(k)
    return save_npz(
        path,
        {
            "W": w,
            "C": c,
            "reconstruction": dec.reconstruct(k),
            "data": dec.centred,
            "mean": np.asarray(mean, dtype=np.float64),
            "vaf": dec.vaf,
            "k": np.array(k),
            "kind": np.array(dec.kind),
            "method": np.array(dec.method),
            "split": np.array(bool(split)),
        },
    )


def load_synergies(path: str | os.PathLike[str]) -> dict[str, Any]:
    """Read a :func:`save_synergies` file: a dict of its arrays (strings and scalars as Python values)."""
    arrays: Mapping[str, np.ndarray] = load_npz(path, required=SYNERGY_FILE_KEYS)
    out: dict[str, Any] = dict(arrays)
    for key in ("kind", "method"):
        out[key] = str(arrays[key])
    out["k"] = int(arrays["k"])
    out["split"] = bool(arrays["split"])
    return out


def synergy_of_file(
    path: str | os.PathLike[str],
    kind: Literal["spatial", "spatiotemporal", "temporal"],
    *,
    start: int = 0,
    length: int | None = None,
    align_joint: int | None = None,
    definition: Definition = "vaf",
    out: str | os.PathLike[str] | None = None,
    key: str | None = None,
    method: Method = "pca",
    nmf_options: Mapping[str, Any] | None = None,
    save: str | os.PathLike[str] | None = None,
    save_k: int | None = None,
    vaf_threshold: float = 0.90,
) -> tuple[SynergyDecomposition, Path]:
    """Load ``path``, decompose its window and write the R² table (default ``<file>.<kind>.<method>.synergy.csv``:
    a PCA run never overwrites an NMF one) and its areas beside it (:func:`area_path`).

    ``definition`` defaults to VAF, the standard for arbitrary data. With ``save``, W, C and the
    reconstruction for ``save_k`` synergies (default: the smallest k with VAF >= ``vaf_threshold``, else K)
    are written there (:func:`save_synergies`).
    """
    data = load_episodes(path, key=key)
    dec = analyze_array(
        data, kind, start=start, length=length, align_joint=align_joint, method=method, nmf_options=nmf_options,
        where=str(path),
    )
    target = Path(out) if out is not None else Path(path).with_suffix(f".{kind}.{method}.synergy.csv")
    if save is not None:
        from motorsynergy.synergy.criteria import smallest_k

        k = save_k if save_k is not None else (smallest_k(dec.vaf, vaf_threshold) or dec.n_components)
        if not 1 <= k <= dec.n_components:
            raise MotorsynergyError(
                f"{k} synergies asked for, but {dec.n_components} were computed",
                where="--k",
                fix=f"use --k in 1..{dec.n_components}",
            )
    columns = tool_columns(dec)
    written = write_csv(target, columns, [{c: row[c] for c in columns} for row in tool_rows(dec, definition)])
    areas = area_row(dec, definition)
    write_csv(area_path(target), tuple(areas), [areas])
    if save is not None:
        stop = data.shape[1] if length is None else start + length
        split = bool((nmf_options or {}).get("split", False))
        mean = np.zeros(dec.centred.shape[2])
        if kind == "spatial" and method == "pca":
            mean = data[:, start:stop].reshape(-1, data.shape[2]).mean(axis=0)
        elif kind != "spatial":  # per-episode, per-joint means: one row per episode
            mean = data[:, start:stop].mean(axis=1)
        save_synergies(dec, save, k, mean=mean, split=split)
    return dec, written
