"""The tables the figures read, and groups of runs to compare.

Why a module of its own: every figure reads the same few files (``run.json``, ``synergy.csv``,
``synergy_long.csv``, ``progress.csv``, ``rollouts/<epoch>.npz``); reading them once, checking their
columns once and converting checkpoints to environment steps once keeps the figure functions short
and the error messages the same everywhere. A missing column names the column, the file and the
command that writes it.

Groups: a :class:`Group` is a label and its runs (the papers' "HC 2/4/6 dof", "SAC vs TD3", gait,
speed or spring comparisons). Groups come from folders (every run below a folder; by default one
group per env id), from ``LABEL=PATH`` arguments, or from a small group file (:func:`read_group_file`).
Figures split a group by algorithm when its runs were trained with more than one.
"""

from __future__ import annotations

import csv
import functools
import json
import math
import os
import tomllib
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from motorsynergy.errors import MotorsynergyError, require_names
from motorsynergy.fileio import read_json
from motorsynergy.rundata import rollout_files
from motorsynergy.synergy.analysis import SYNERGY_COLUMNS

__all__ = [
    "DEFAULT_STEPS_PER_EPOCH",
    "Group",
    "Run",
    "Series",
    "find_run_dirs",
    "groups_from",
    "read_group_file",
    "read_table",
    "series_of",
]

#: Environment steps per epoch assumed when a run records none (imported reference runs: 1000).
DEFAULT_STEPS_PER_EPOCH = 1000

#: Which command writes each table (named in the error when a table or a column is missing).
MADE_BY = {
    "synergy.csv": "motorsynergy analyze",
    "synergy_long.csv": "motorsynergy analyze",
    "progress.csv": "motorsynergy train",
    "summary.csv": "motorsynergy summarize",
    "run.json": "motorsynergy train",
}


def read_table(
    path: str | os.PathLike[str], required: Sequence[str] = (), *, command: str | None = None
) -> dict[str, np.ndarray]:
    """Read a CSV into columns: floats where every value parses as a number, strings otherwise.

    A missing file or a missing ``required`` column raises :class:`MotorsynergyError` naming the
    column and the command that makes the table (``command``, default by file name).
    """
    path = Path(path)
    command = command or MADE_BY.get(path.name, "motorsynergy run")
    target = path.parent.parent if path.parent.name == "summary" else path.parent
    if not path.is_file():
        raise MotorsynergyError(
            f"{path.name} not found", where=str(path), fix=f"make it with `{command} {target}`"
        )
    with path.open(newline="", encoding="utf-8") as handle:
        reader = csv.DictReader(handle)
        rows = list(reader)
        fields = list(reader.fieldnames or [])
    require_names(required, fields, kind="columns", where=str(path),
                  fix=f"make it again with `{command} {target}`")
    table: dict[str, np.ndarray] = {}
    for name in fields:
        values = [row.get(name) or "nan" for row in rows]
        try:
            table[name] = np.array([float(v) for v in values], dtype=np.float64)
        except ValueError:
            table[name] = np.array(values, dtype=object)
    return table


@dataclass(frozen=True, eq=False)
class Run:
    """One run folder (``<experiment>/<env-id>/<algo>/seed-<k>``) and its tables, each read once."""

    path: Path
    meta: Mapping[str, Any] = field(repr=False)

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> Run:
        path = Path(path)
        if not (path / "run.json").is_file():
            raise MotorsynergyError(
                "not a run folder (no run.json)", where=str(path), fix="pass a folder made by `motorsynergy run`"
            )
        return cls(path, read_json(path / "run.json"))

    @property
    def env_id(self) -> str:
        return str(self.meta.get("env_id", self.path.parent.parent.name))

    @property
    def algo(self) -> str:
        algo = str(self.meta.get("algo", self.path.parent.name))
        return algo.upper() if algo.lower() in ("sac", "td3") else algo

    @property
    def seed(self) -> str:
        return str(self.meta.get("seed", self.path.name.removeprefix("seed-")))

    @property
    def label(self) -> str:
        return f"{self.env_id}/{self.algo}/seed-{self.seed}"

    # -- environment steps ---------------------------------------------------------------------------
    @functools.cached_property
    def _steps(self) -> tuple[dict[int, float], float, bool]:
        """(epoch -> env steps from progress.csv, steps per epoch, whether that number is assumed)."""
        known: dict[int, float] = {}
        progress = self.path / "progress.csv"
        if progress.is_file():
            table = read_table(progress)
            if "epoch" in table and "env_steps" in table and table["epoch"].dtype != object:
                known = {
                    int(e): float(s)
                    for e, s in zip(table["epoch"], table["env_steps"], strict=True)
                    if math.isfinite(e) and math.isfinite(s)
                }
        length = (
            (self.meta.get("config") or {}).get("epoch_length")
            if isinstance(self.meta.get("config"), dict)
            else None
        )
        if length is None and known:
            epoch = max(known)
            length = known[epoch] / epoch if epoch else None
        assumed = length is None
        return known, float(length or DEFAULT_STEPS_PER_EPOCH), assumed

    @property
    def steps_assumed(self) -> bool:
        """True when the run records no steps per epoch and :data:`DEFAULT_STEPS_PER_EPOCH` is used."""
        return self._steps[2]

    def env_steps(self, epochs: Iterable[float]) -> np.ndarray:
        """Environment steps at the end of each epoch (progress.csv, else epoch x steps per epoch)."""
        known, per_epoch, _ = self._steps
        return np.array([known.get(int(e), float(e) * per_epoch) for e in epochs], dtype=np.float64)

    # -- tables --------------------------------------------------------------------------------------
    @functools.cached_property
    def synergy(self) -> dict[str, np.ndarray]:
        """``synergy.csv`` in **training order** with ``epoch`` and ``env_steps`` columns added."""
        table = read_table(self.path / "synergy.csv", SYNERGY_COLUMNS)
        order = slice(None, None, -1)  # the file runs from the last checkpoint to the first
        out = {name: np.asarray(values[order]) for name, values in table.items()}
        numeric = [name for name in SYNERGY_COLUMNS[1:] if out[name].dtype == object]
        try:
            out["epoch"] = np.array([float(str(c).lstrip("C")) for c in out["Checkpoint"]], dtype=np.float64)
        except ValueError:
            numeric.insert(0, "Checkpoint")
        if numeric:
            raise MotorsynergyError(
                f"synergy.csv column {numeric[0]!r} holds values that are not numbers (or C<epoch>)",
                where=str(self.path / "synergy.csv"),
                fix=f"make it again with `motorsynergy analyze {self.path}`",
            )
        sort = np.argsort(out["epoch"], kind="stable")
        out = {name: values[sort] for name, values in out.items()}
        out["env_steps"] = self.env_steps(out["epoch"])
        return out

    @functools.cached_property
    def long(self) -> dict[str, np.ndarray]:
        """``synergy_long.csv`` (one row per checkpoint, metric and k)."""
        return read_table(self.path / "synergy_long.csv", ("epoch", "metric", "k", "value"))

    def r2_curves(self, kind: str, definition: str = "reference") -> tuple[np.ndarray, np.ndarray]:
        """(epochs, R² of shape (n_checkpoints, K)) in training order, from ``synergy_long.csv``.

        ``kind`` is ``"spatial"`` or ``"spatiotemporal"``, ``definition`` ``"reference"`` or ``"vaf"``.
        """
        table = self.long
        mask = table["metric"] == f"{kind}/r2_{definition}"
        if not mask.any():
            raise MotorsynergyError(
                f"synergy_long.csv has no rows of metric {kind}/r2_{definition!s}",
                where=str(self.path / "synergy_long.csv"),
                fix=f"make it again with `motorsynergy analyze {self.path}`",
            )
        epochs = table["epoch"][mask].astype(float)
        ks = table["k"][mask].astype(float).astype(int)
        values = table["value"][mask].astype(float)
        unique = np.unique(epochs)
        curves = np.full((unique.size, int(ks.max())), np.nan)
        curves[np.searchsorted(unique, epochs), ks - 1] = values
        return unique, curves

    @functools.cached_property
    def progress(self) -> dict[str, np.ndarray]:
        """``progress.csv`` with an ``env_steps`` column (one row per epoch)."""
        return read_table(self.path / "progress.csv", ("epoch", "env_steps"))

    def rollout_epochs(self) -> list[int]:
        """Epochs with a ``rollouts/<epoch>.npz`` file, in training order."""
        return [epoch for epoch, _ in rollout_files(self.path)]

    def videos(self) -> list[Path]:
        """Videos of the policy, ``videos/<epoch:06d>.mp4`` or ``.gif``, in epoch order."""
        folder = self.path / "videos"
        found = [p for p in folder.glob("*") if p.suffix.lower() in (".mp4", ".gif", ".webm") and p.stem.isdigit()]
        return sorted(found, key=lambda p: (int(p.stem), p.suffix))


@dataclass(frozen=True, eq=False)
class Group:
    """A label and its runs (all seeds, possibly several algorithms)."""

    label: str
    runs: tuple[Run, ...]


@dataclass(frozen=True, eq=False)
class Series:
    """The runs of one group and one algorithm: one line (mean ± std over seeds) in a figure."""

    label: str
    runs: tuple[Run, ...]


def find_run_dirs(path: str | os.PathLike[str]) -> list[Path]:
    """Run folders at or below ``path`` (a folder holding ``run.json``), sorted."""
    path = Path(path)
    if (path / "run.json").is_file():
        return [path]
    if not path.is_dir():
        raise MotorsynergyError("folder not found", where=str(path), fix="check the path")
    return sorted(p.parent for p in path.rglob("run.json") if "checkpoints" not in p.parts)


def read_group_file(path: str | os.PathLike[str]) -> list[tuple[str, list[Path]]]:
    """Groups from a TOML or JSON file: labels and run folders (paths relative to the file).

    The file holds a table ``groups`` whose keys are the labels, in order, and whose values are
    lists of folders (a run, an algorithm folder, an env folder or an experiment)::

        # hc_dof.toml: the paper's "HC 2/4/6 dof" comparison
        [groups]
        "2 dof" = ["results/paper2/HalfCheetah2dof-Energy0-v0"]
        "4 dof" = ["results/paper2/HalfCheetah4dof-Energy0-v0"]
        "6 dof" = ["results/paper1/HalfCheetah-Energy0-v0"]
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
        data = json.loads(text) if path.suffix.lower() == ".json" else tomllib.loads(text)
    except (OSError, ValueError) as exc:
        raise MotorsynergyError(f"cannot read the group file ({exc})", where=str(path)) from exc
    groups = data.get("groups") if isinstance(data, dict) else None
    if not isinstance(groups, dict) or not groups:
        raise MotorsynergyError(
            "a group file needs a non-empty table 'groups' of label = [folders]",
            where=str(path),
            fix='write e.g.  [groups]\n"2 dof" = ["results/hc2"]',
        )
    out = []
    for label, folders in groups.items():
        folders = [folders] if isinstance(folders, str) else list(folders)
        out.append((str(label), [(path.parent / str(f)) for f in folders]))
    return out


def groups_from(sources: Sequence[str | os.PathLike[str]]) -> list[Group]:
    """Groups from command-line style sources, in order.

    Each source is a folder (its runs, one group per env id), ``LABEL=FOLDER`` (all its runs in one
    group called LABEL) or a ``.toml``/``.json`` group file (:func:`read_group_file`).
    """
    labelled: list[tuple[str | None, list[Path], str]] = []  # (label or None = by env id, folders, source)
    for source in sources:
        text = str(source)
        if text.lower().endswith((".toml", ".json")) and Path(text).is_file():
            labelled += [(label, folders, text) for label, folders in read_group_file(text)]
        elif "=" in text and not Path(text).exists():
            label, _, folder = text.partition("=")
            labelled.append((label, [Path(folder)], text))
        else:
            labelled.append((None, [Path(text)], text))
    groups: list[Group] = []
    for label, folders, source in labelled:
        runs = [Run.load(d) for f in folders for d in find_run_dirs(f)]
        if not runs:
            raise MotorsynergyError(
                "no runs (folders with a run.json) here",
                where=source,
                fix="pass an experiment or run folder made by `motorsynergy run`",
            )
        if label is not None:
            groups.append(Group(label, tuple(runs)))
            continue
        by_env: dict[str, list[Run]] = {}
        for run in runs:
            by_env.setdefault(run.env_id, []).append(run)
        prefix = f"{Path(source).name}: " if len(labelled) > 1 else ""
        groups += [Group(prefix + env, tuple(rs)) for env, rs in by_env.items()]
    return groups


def series_of(groups: Sequence[Group]) -> list[Series]:
    """One series per (group, algorithm); the algorithm is named only when there are several."""
    algos = {run.algo for g in groups for run in g.runs}
    out = []
    for group in groups:
        by_algo: dict[str, list[Run]] = {}
        for run in group.runs:
            by_algo.setdefault(run.algo, []).append(run)
        for algo, runs in sorted(by_algo.items(), key=lambda kv: (kv[0] not in ("SAC", "TD3"), kv[0])):
            label = f"{group.label} ({algo})" if len(algos) > 1 else group.label
            out.append(Series(label, tuple(runs)))
    return out
