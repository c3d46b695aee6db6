r"""``checkpoints.csv``: one row per analysed checkpoint, in training order, with what a claim needs beside SA.

``synergy.csv`` keeps the reference's columns and order (final checkpoint first). The claims
(docs/reproducing.md, 'Claims') also need, per checkpoint, the training step, the achieved speed
and distance, and SA on a window that does not shrink as the agent speeds up; this table holds them,
all numeric so that ``np.genfromtxt(path, delimiter=",", names=True)`` reads it.

Per checkpoint, over its N analysed episodes of lengths :math:`L_e` and forward velocity :math:`v_{e,t}`
(the ``forward_velocity`` info term, m/s) with control period :math:`\Delta t`:

* ``speed_m_s`` :math:`= \frac1N \sum_e \frac1{L_e}\sum_t v_{e,t}` (the mean forward speed),
* ``distance_m`` :math:`= \frac1N \sum_e \Delta t \sum_t v_{e,t}` (the mean distance per episode),
* ``energy_per_m`` :math:`= E / \text{distance}` (a ratio of means, like PI; NaN when the agent did not
  move forward),
* ``SA_fixed``: the spatiotemporal area on ``[start, start + robust_length)``
  (:attr:`motorsynergy.synergy.settings.AnalysisSettings.robust_length`).

Tasks without a forward velocity (the arms, the squats) have NaN speed and distance.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from motorsynergy.errors import MotorsynergyError
from motorsynergy.infokeys import ENERGY, FORWARD_VELOCITY
from motorsynergy.rundata import episode_sums
from motorsynergy.synergy.tables import read_csv, write_csv

__all__ = [
    "CHECKPOINT_COLUMNS",
    "checkpoint_row",
    "checkpoint_table_path",
    "epoch_length",
    "motion_stats",
    "read_checkpoint_table",
    "write_checkpoint_table",
]

#: Columns of ``checkpoints.csv`` (units in the names; E is the papers' energy proxy, P its return).
CHECKPOINT_COLUMNS = (
    "epoch",
    "env_steps",
    "SA",
    "SA_fixed",
    "spatial_area",
    "window_length",
    "fixed_window_length",
    "P",
    "E",
    "PI",
    "PP",
    "PPI",
    "speed_m_s",
    "distance_m",
    "energy_per_m",
    "episode_steps",
)


def checkpoint_table_path(run_dir: str | os.PathLike[str], *, no_div: bool = False) -> Path:
    """``<run>/checkpoints.csv`` (``checkpoints_no_div.csv`` after divergence removal)."""
    return Path(run_dir) / ("checkpoints_no_div.csv" if no_div else "checkpoints.csv")


def epoch_length(meta: Mapping[str, Any]) -> int | None:
    """Env steps per epoch of a run (``run.json`` config), ``None`` when it does not say (legacy imports)."""
    config = meta.get("config")
    value = config.get("epoch_length") if isinstance(config, Mapping) else None
    return int(value) if isinstance(value, int | float) and value > 0 else None


def motion_stats(rollouts: Any, dt: float) -> dict[str, float]:
    """Mean speed, distance, energy per metre and episode length of one checkpoint's rollouts."""
    lengths = np.asarray(rollouts.lengths, dtype=np.int64)
    info = rollouts.info
    out = {"speed_m_s": math.nan, "distance_m": math.nan, "energy_per_m": math.nan,
           "episode_steps": float(lengths.mean())}
    if FORWARD_VELOCITY not in info or ENERGY not in info:
        return out
    energy = episode_sums(info[ENERGY], lengths)
    per_episode = episode_sums(info[FORWARD_VELOCITY], lengths)
    distance = float((per_episode * dt).mean())
    out["speed_m_s"] = float((per_episode / np.maximum(lengths, 1)).mean())
    out["distance_m"] = distance
    out["energy_per_m"] = float(energy.mean() / distance) if distance > 0 else math.nan
    return out


def checkpoint_row(result: Any, indices: Mapping[str, float], motion: Mapping[str, float],
                   steps_per_epoch: int | None) -> dict[str, float]:
    """One row of :data:`CHECKPOINT_COLUMNS` from an analysed checkpoint (``CheckpointSynergy``)."""
    fixed = result.fixed
    return {
        "epoch": float(result.epoch),
        "env_steps": float(result.epoch * steps_per_epoch) if steps_per_epoch else math.nan,
        "SA": result.spatiotemporal.area("reference"),
        "SA_fixed": fixed.area("reference") if fixed is not None else math.nan,
        "spatial_area": result.spatial.area("reference"),
        "window_length": float(result.window.length),
        "fixed_window_length": float(result.fixed_window.length) if result.fixed_window else math.nan,
        "P": indices["P"],
        "E": indices["E"],
        "PI": indices["PI"],
        "PP": indices["PP"],
        "PPI": indices["PPI"],
        **{k: float(motion[k]) for k in ("speed_m_s", "distance_m", "energy_per_m", "episode_steps")},
    }


def write_checkpoint_table(path: Path, rows: Sequence[Mapping[str, float]]) -> Path:
    """Write ``rows`` sorted by epoch (training order)."""
    return write_csv(path, CHECKPOINT_COLUMNS, sorted(rows, key=lambda r: r["epoch"]))


def read_checkpoint_table(run_dir: str | os.PathLike[str]) -> dict[str, np.ndarray]:
    """The columns of ``<run>/checkpoints.csv`` as float arrays, in training order."""
    path = checkpoint_table_path(run_dir)
    if not path.is_file():
        raise MotorsynergyError("no checkpoints.csv (the run was analysed by an older version)", where=str(path),
                                fix=f"analyse it again: motorsynergy analyze {Path(run_dir)}")
    rows = read_csv(path, required=CHECKPOINT_COLUMNS)
    try:
        table = {c: np.array([float(r[c]) for r in rows], dtype=np.float64) for c in CHECKPOINT_COLUMNS}
    except ValueError as exc:
        raise MotorsynergyError(f"non-numeric value ({exc})", where=str(path),
                                fix=f"analyse it again: motorsynergy analyze {Path(run_dir)}") from exc
    order = np.argsort(table["epoch"], kind="stable")
    return {c: v[order] for c, v in table.items()}
