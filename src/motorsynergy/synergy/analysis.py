"""Synergy analysis of arrays, checkpoints, runs and experiments (the reference recipe, docs/reference.md,
'Analysis').

Per checkpoint: first ``n_episodes`` episodes -> end-aligned trim of unequal episodes (docs/reference.md, 'Unequal
episode lengths') -> window (docs/reference.md, 'Synergy settings table') -> phase roll (docs/reference.md, 'Phase
alignment', spatiotemporal only) -> one SVD for the spatiotemporal curve (docs/reference.md, 'Spatiotemporal
synergy'), one eigendecomposition for the spatial curve (docs/reference.md, 'Spatial synergy') -> areas with the
reference Simpson weights (docs/reference.md, 'Simpson weights') -> P, PI, E, PP, PPI (docs/reference.md,
'Performance terms'). Per run, checkpoints are processed from the last to the first, as the reference did, so that
its carried-over window length (docs/reference.md, 'Synergy settings table', ``m <= 300``) is reproduced; optional
divergence removal (docs/reference.md, 'Divergence removal'); the table ``synergy.csv`` has the columns and row
order of the reference ``*_all_surface.csv``.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any, Literal

import numpy as np

from motorsynergy.errors import MotorsynergyError
from motorsynergy.rundata import Rollouts, load_rollouts, read_run_json, require_rollout_files
from motorsynergy.synergy.checkpoint_analysis import CheckpointSynergy, analyze_checkpoint
from motorsynergy.synergy.checkpoints import (
    checkpoint_row,
    checkpoint_table_path,
    epoch_length,
    motion_stats,
    write_checkpoint_table,
)
from motorsynergy.synergy.decompose import (
    Method,
    SynergyDecomposition,
    spatial_synergy,
    spatiotemporal_synergy,
    temporal_synergy,
)
from motorsynergy.synergy.performance import divergent_checkpoints, performance_indices
from motorsynergy.synergy.preprocess import check_episodes, phase_align
from motorsynergy.synergy.settings import AnalysisSettings, analysis_settings
from motorsynergy.synergy.tables import write_csv

__all__ = [
    "SYNERGY_COLUMNS",
    "CheckpointSynergy",
    "analyze_array",
    "analyze_checkpoint",
    "analyze_experiment",
    "analyze_run",
    "find_runs",
    "synergy_csv_path",
]

#: Columns of ``synergy.csv``, those of the reference ``*_all_surface.csv`` (docs/reference.md, 'Synergy CSV').
SYNERGY_COLUMNS = ("Checkpoint", "Surface Area", "P", "PI", "E", "PP", "PPI", "Spatial area")


def analyze_array(
    x: np.ndarray,
    kind: Literal["spatial", "spatiotemporal", "temporal"],
    *,
    start: int = 0,
    length: int | None = None,
    align_joint: int | None = None,
    n_components: int | None = None,
    method: Method = "pca",
    nmf_options: Mapping[str, Any] | None = None,
    where: str = "data",
) -> SynergyDecomposition:
    """Synergies of any (n_episodes, n_steps, n_joints) array with a fixed window (the generic tool).

    Parameters
    ----------
    x : ndarray of shape (n_episodes, n_steps, n_joints)
    kind : {"spatial", "spatiotemporal", "temporal"}
    start, length : int
        Window ``[start, start + length)``; ``length=None`` runs to the end.
    align_joint : int, optional
        Phase-align each episode's window to the argmax of this joint (docs/reference.md, 'Phase
        alignment') before a spatiotemporal decomposition; ``None`` keeps the data as it is. Spatial
        results never depend on it.
    n_components : int, optional
        K (default: ``n_episodes - 1`` spatiotemporal, ``n_joints`` spatial, ``min(N*D, T)`` temporal).
    method : {"pca", "nmf"}
        ``"nmf"`` is spatial only; ``nmf_options`` go to :func:`~motorsynergy.synergy.decompose.spatial_synergy`
        (``split``, ``restarts``, ``seed``, ``tol``, ``max_iter``).
    """
    arr = check_episodes(x, where=where)
    n_steps = arr.shape[1]
    stop = n_steps if length is None else start + length
    if start < 0 or (length is not None and length < 1) or stop > n_steps:
        raise MotorsynergyError(
            f"window [{start}, {stop}) does not fit in {n_steps} steps",
            where=where,
            fix=f"choose START >= 0 and START + LENGTH <= {n_steps}",
        )
    win = arr[:, start:stop]
    if method != "pca" and kind != "spatial":
        raise MotorsynergyError(
            f"method {method!r} is available for spatial synergies only", where="method",
            fix="use --type spatial with --method nmf",
        )
    if kind == "spatial":
        return spatial_synergy(win, n_components, method=method, where=where, **dict(nmf_options or {}))
    if kind == "temporal":
        return temporal_synergy(win, n_components, where=where)
    if kind == "spatiotemporal":
        if align_joint is not None:
            win = phase_align(win, align_joint)
        return spatiotemporal_synergy(win, n_components, where=where)
    raise MotorsynergyError(
        f"unknown synergy type {kind!r}", where="type", fix="use 'spatial', 'spatiotemporal' or 'temporal'"
    )


def synergy_csv_path(run_dir: str | os.PathLike[str], *, no_div: bool = False) -> Path:
    """``<run>/synergy.csv``, or ``<run>/synergy_no_div.csv`` after divergence removal."""
    return Path(run_dir) / ("synergy_no_div.csv" if no_div else "synergy.csv")


def _stat(rollouts: Rollouts, name: str, path: Path, *, required: bool = True) -> float:
    value = rollouts.stats.get(name)
    if value is None:
        if not required:
            return float("nan")
        raise MotorsynergyError(
            f"rollout file has no stats/{name}", where=str(path), fix="collect the checkpoint again"
        )
    return float(value)


def _check_origin(rollouts: Rollouts, epoch: int, run: Path, path: Path) -> None:
    """Refuse a rollout file whose stored epoch or run differs from its file name and folder."""
    label = "/".join(run.resolve().parts[-3:])
    if int(rollouts.epoch) != int(epoch):
        raise MotorsynergyError(
            f"the file holds the rollouts of epoch {rollouts.epoch}, but its name says epoch {epoch}",
            where=str(path), fix="delete it and collect that checkpoint again (motorsynergy collect)")
    if rollouts.source is not None and run.name.startswith("seed-") and rollouts.source != label:
        raise MotorsynergyError(
            f"the file was collected from run {rollouts.source}, not from this run ({label})",
            where=str(path), fix="delete it and collect that checkpoint again (motorsynergy collect)")


def analyze_run(
    run_dir: str | os.PathLike[str],
    settings: AnalysisSettings | None = None,
    *,
    no_div: bool = False,
    initial_length: int | None = None,
    overrides: Mapping[str, Any] | None = None,
) -> Path:
    """Analyse every ``rollouts/<epoch>.npz`` of a run and write ``synergy.csv`` (+ ``synergy_long.csv``).

    Parameters
    ----------
    run_dir : path
        A run folder (``run.json`` + ``rollouts/``).
    settings : AnalysisSettings, optional
        Default: ``analysis_settings(run.json["analysis_agent"])``.
    no_div : bool
        Remove divergent checkpoints (docs/reference.md, 'Divergence removal') and write
        ``synergy_no_div.csv`` instead.
    initial_length : int, optional
        Window length carried into the first checkpoint with m <= 300 (default ``settings.initial_length``).
    overrides : mapping, optional
        Fields of :class:`AnalysisSettings` to change for this analysis (e.g. ``{"start": 250}``).

    Returns
    -------
    Path of the written table. Rows run from the last checkpoint to the first; columns are
    :data:`SYNERGY_COLUMNS`; ``Checkpoint`` is ``C<epoch>``. The long table has one row per
    (checkpoint, metric, k) with both R² definitions, both areas, the window and the indices.
    Nothing is written unless every checkpoint is analysed.
    """
    run = Path(run_dir)
    meta = read_run_json(run)
    settings = _run_settings(run, meta, settings, overrides)
    results, motion = _analyse_checkpoints(run, settings, initial_length)
    if no_div:
        p_training_order = np.array([ind["P"] for _, ind in reversed(results)])
        drop = divergent_checkpoints(p_training_order, settings.div_rate)[::-1]
        motion = [m for m, d in zip(motion, drop, strict=True) if not d]
        results = [r for r, d in zip(results, drop, strict=True) if not d]
    rows, long_rows = [], []
    for result, ind in results:
        name = f"C{result.epoch}"
        rows.append({"Checkpoint": name, "Surface Area": result.spatiotemporal.area("reference"), **ind,
                     "Spatial area": result.spatial.area("reference")})
        long_rows.extend(_long_rows(name, result, ind))
    out = synergy_csv_path(run, no_div=no_div)
    write_csv(out.with_name(out.stem.replace("synergy", "synergy_long") + ".csv"), LONG_COLUMNS, long_rows)
    write_checkpoint_table(checkpoint_table_path(run, no_div=no_div),
                           [checkpoint_row(r, ind, m, epoch_length(meta)) for (r, ind), m in
                            zip(results, motion, strict=True)])
    return write_csv(out, SYNERGY_COLUMNS, rows)


def _run_settings(run: Path, meta: Mapping[str, Any], settings: AnalysisSettings | None,
                  overrides: Mapping[str, Any] | None) -> AnalysisSettings:
    """The given settings, else those of run.json's ``analysis_agent``; then the overrides."""
    if settings is None:
        agent = meta.get("analysis_agent")
        if not agent:
            raise MotorsynergyError(
                "run.json has no analysis_agent",
                where=str(run / "run.json"),
                fix='add it (e.g. "HC"), or pass settings explicitly',
            )
        settings = analysis_settings(str(agent))
    return settings.replace(**overrides) if overrides else settings


def _analyse_checkpoints(run: Path, settings: AnalysisSettings, initial_length: int | None
                         ) -> tuple[list[tuple[CheckpointSynergy, dict[str, float]]], list[dict[str, float]]]:
    """Every checkpoint's analysis and indices, and its motion statistics, from the last to the first."""
    files = require_rollout_files(run)
    results: list[tuple[CheckpointSynergy, dict[str, float]]] = []
    motion: list[dict[str, float]] = []
    carried = initial_length
    # final -> first, the reference order (docs/reference.md, 'Synergy CSV'), for the window carry-over ('Synergy
    # settings table')
    for epoch, path in reversed(files):
        rollouts = load_rollouts(path)
        _check_origin(rollouts, epoch, run, path)
        result = analyze_checkpoint(rollouts, settings, carried, where=str(path))
        carried = result.window.length
        indices = performance_indices(
            _stat(rollouts, "ori_return_mean", path),
            _stat(rollouts, "energy_mean", path),
            _stat(rollouts, "pure_return_mean", path, required=False),
        )
        results.append((result, indices))
        motion.append(motion_stats(rollouts, settings.dt))
    return results, motion


#: Columns of the tidy ``synergy_long.csv``.
LONG_COLUMNS = ("checkpoint", "epoch", "metric", "k", "value")


def _long_rows(name: str, result: CheckpointSynergy, ind: dict[str, float]) -> list[dict[str, object]]:
    rows: list[dict[str, object]] = []

    def add(metric: str, value: float, k: int | str = "") -> None:
        rows.append({"checkpoint": name, "epoch": result.epoch, "metric": metric, "k": k, "value": value})

    for kind, dec in (("spatiotemporal", result.spatiotemporal), ("spatial", result.spatial)):
        for definition in ("reference", "vaf"):
            for k, value in enumerate(dec.r2(definition), start=1):
                add(f"{kind}/r2_{definition}", float(value), k)
            add(f"{kind}/area_{definition}", dec.area(definition))
    add("window/start", float(result.window.start))
    add("window/length", float(result.window.length))
    add("window/common_length", float(result.common_length))
    add("spatiotemporal/n_components", float(result.window.n_components))
    for key, value in ind.items():
        add(f"performance/{key}", value)
    return rows


def find_runs(experiment_dir: str | os.PathLike[str]) -> list[Path]:
    """Run folders ``<experiment>/<env-id>/<algo>/seed-<k>`` holding a ``run.json``, sorted."""
    root = Path(experiment_dir)
    if not root.is_dir():
        raise MotorsynergyError("folder not found", where=str(root), fix="check the experiment path")
    return sorted(p.parent for p in root.glob("*/*/seed-*/run.json"))


def analyze_experiment(
    experiment_dir: str | os.PathLike[str],
    settings: AnalysisSettings | None = None,
    *,
    no_div: bool = False,
    initial_length: int | None = None,
    overrides: Mapping[str, Any] | None = None,
) -> list[Path]:
    """:func:`analyze_run` on every run of an experiment; returns the written tables.

    Every run starts with the same ``initial_length`` (the reference also carried the window length
    from one trial to the next in command-line order; that order is not part of a run, so it is not
    reproduced).
    """
    runs = find_runs(experiment_dir)
    if not runs:
        raise MotorsynergyError(
            "no runs (<env-id>/<algo>/seed-<k>/run.json) in this folder",
            where=str(experiment_dir),
            fix="pass an experiment folder, e.g. results/legacy",
        )
    return [
        analyze_run(run, settings, no_div=no_div, initial_length=initial_length, overrides=overrides)
        for run in runs
    ]
