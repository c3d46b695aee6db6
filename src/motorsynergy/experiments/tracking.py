"""Experiment tracking: TensorBoard event files and Weights & Biases runs, behind the progress hook.

Nothing here is needed to train: ``progress.csv`` and ``synergy.csv`` are the record. A tracker
is a second consumer of the same rows, chosen with ``--log tensorboard`` / ``--log wandb``
(or ``log = ["tensorboard"]`` in a config file)::

    tracking = Tracking(["tensorboard"], config=config_dict)
    train(config, progress_fn=tracking.progress_fn(display_fn))   # every epoch row of every seed
    tracking.log_synergy(run_dir)                                 # each checkpoint's synergy row
    tracking.close()

What the backends receive:

* per epoch and seed: the full row of that seed's ``progress.csv`` (``epoch``, ``env_steps``,
  ``train/sps``, ``train/return``, ``eval/return_mean``, ``eval/ori_return_mean`` (P),
  ``eval/energy_mean`` (E), every ``train/<loss>``, ``train/alpha``, ...), numbers only;
* after the analysis: each row of the run's ``synergy.csv`` as ``synergy/<name>`` with the names of
  ``checkpoints.csv`` (``synergy/SA``, ``synergy/spatial_area``, ``synergy/P``, ``synergy/E``, ...;
  :data:`TIDY_NAMES`); TensorBoard leaves NaN values out.

The step of every value is the number of env steps (warm-up included, as ``progress.csv``'s
``env_steps``): a checkpoint's synergy row sits at the env steps of its epoch (read from the run's
``progress.csv``), so training curves and synergy curves share one axis, and runs with different
epoch lengths line up.

* ``tensorboard`` writes ``<run>/tensorboard/events.out.tfevents.*`` with ``tensorboardX``
  (light, no PyTorch or TensorFlow): ``tensorboard --logdir results/<experiment>``.
* ``wandb`` makes one W&B run per seed (name ``<env-id>/<algo>/seed-<k>``, group = experiment,
  files under ``<run>/wandb/``); ``WANDB_MODE=offline`` keeps everything local
  (``wandb sync`` uploads it later). Install with ``pip install motorsynergy[wandb]``.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any, Protocol

from motorsynergy.errors import MotorsynergyError

__all__ = ["BACKENDS", "TensorBoardBackend", "Tracking", "WandbBackend", "numeric_items"]

#: Names accepted by ``--log``.
BACKENDS = ("tensorboard", "wandb")

ProgressFn = Callable[[int, dict[str, Any]], None]


def numeric_items(row: Mapping[str, Any], prefix: str = "") -> dict[str, float]:
    """The entries of ``row`` that are numbers (NaN kept), as floats, keys prefixed.

    >>> numeric_items({"epoch": 3, "train/sps": 10.5, "run": "x", "ok": True}, "a/")
    {'a/epoch': 3.0, 'a/train/sps': 10.5}
    """
    out = {}
    for key, value in row.items():
        if isinstance(value, bool):
            continue
        if not isinstance(value, int | float):
            try:
                value = float(value)  # CSV text
            except (TypeError, ValueError):
                continue
        out[prefix + key] = float(value)
    return out


class Backend(Protocol):
    """One tracking backend: rows in, files (or a service) out."""

    def log(self, run: Path, step: int, values: Mapping[str, float]) -> None: ...

    def close(self) -> None: ...


class TensorBoardBackend:
    """One ``tensorboardX.SummaryWriter`` per run folder, writing ``<run>/tensorboard/`` (finite values only)."""

    def __init__(self) -> None:
        try:
            from tensorboardX import SummaryWriter
        except ModuleNotFoundError as exc:
            raise MotorsynergyError("--log tensorboard needs the tensorboardX package", where="--log",
                                    fix="pip install 'motorsynergy[tracking]'") from exc
        self._writer_type = SummaryWriter
        self._writers: dict[Path, Any] = {}

    def log(self, run: Path, step: int, values: Mapping[str, float]) -> None:
        writer = self._writers.get(run)
        if writer is None:
            writer = self._writers[run] = self._writer_type(logdir=str(run / "tensorboard"), flush_secs=30)
        for key, value in values.items():
            if math.isfinite(value):  # TensorBoard cannot plot NaN (an env without P or E, a NaN area)
                writer.add_scalar(key.replace(" ", "_"), value, global_step=step)

    def close(self) -> None:
        for writer in self._writers.values():
            writer.close()
        self._writers.clear()


class WandbBackend:
    """One W&B run per run folder (files under ``<run>/wandb``); ``WANDB_MODE=offline`` stays local."""

    def __init__(self, config: Mapping[str, Any] | None = None, project: str | None = None) -> None:
        try:
            import wandb
        except ModuleNotFoundError as exc:
            raise MotorsynergyError("--log wandb needs the wandb package", where="--log",
                                    fix="pip install 'motorsynergy[wandb]'") from exc
        self._wandb = wandb
        self._config = dict(config or {})
        self._project = project or os.environ.get("WANDB_PROJECT", "motorsynergy")
        self._runs: dict[Path, Any] = {}

    def log(self, run: Path, step: int, values: Mapping[str, float]) -> None:
        handle = self._runs.get(run)
        if handle is None:
            parts = run.parts
            handle = self._runs[run] = self._wandb.init(
                project=self._project, name="/".join(parts[-3:]), group=parts[-4] if len(parts) >= 4 else None,
                dir=str(run), config=self._config, reinit="create_new")
        handle.log(dict(values), step=step)

    def close(self) -> None:
        for handle in self._runs.values():
            handle.finish()
        self._runs.clear()


class Tracking:
    """The chosen backends (none is fine: then every call does nothing).

    Parameters
    ----------
    backends : names from :data:`BACKENDS`.
    config : the command's config as a dict, stored with each W&B run.
    """

    def __init__(self, backends: Iterable[str] = (), *, config: Mapping[str, Any] | None = None) -> None:
        names = list(dict.fromkeys(backends))
        unknown = [n for n in names if n not in BACKENDS]
        if unknown:
            raise MotorsynergyError(f"unknown tracking backend {unknown[0]!r}", where="--log",
                                    fix=f"use {' or '.join(BACKENDS)}")
        self.backends: list[Any] = []
        for name in names:
            self.backends.append(TensorBoardBackend() if name == "tensorboard" else WandbBackend(config))

    def log_epoch(self, run: str | os.PathLike[str], row: Mapping[str, Any]) -> None:
        """One seed's ``progress.csv`` row (the numbers of it) at step ``row["env_steps"]``."""
        values = numeric_items({k: v for k, v in row.items() if k not in ("seed",)})
        if "env_steps" not in values:
            raise MotorsynergyError("a progress row without env_steps", where=str(run),
                                    fix="log rows of progress.csv (they carry env_steps)")
        step = int(values["env_steps"])
        for backend in self.backends:
            backend.log(Path(run), step, values)

    def log_synergy(self, run: str | os.PathLike[str], rows: Sequence[Mapping[str, Any]] | None = None) -> int:
        """Each checkpoint's synergy row as ``synergy/<column>`` at the env steps of its epoch; returns the
        rows logged.

        ``rows`` default: the run's ``synergy.csv`` (no file: nothing is logged). The env steps of each
        epoch come from the run's ``progress.csv``; a row whose epoch it lacks is not logged (its step
        would be a guess).
        """
        run = Path(run)
        if not self.backends:
            return 0
        steps = env_steps_by_epoch(run)
        if rows is None:
            from motorsynergy.synergy.tables import read_csv

            path = run / "synergy.csv"
            if not path.is_file():
                return 0
            rows = read_csv(path)
        logged = 0
        for row in sorted(rows, key=lambda r: _epoch_of(r)):
            epoch = _epoch_of(row)
            if epoch is None or epoch not in steps:
                continue
            named = {TIDY_NAMES.get(k, k): v for k, v in row.items() if k != "Checkpoint"}
            values = numeric_items(named, "synergy/")
            for backend in self.backends:
                backend.log(run, steps[epoch], values)
            logged += 1
        return logged

    def progress_fn(self, inner: ProgressFn | None = None) -> ProgressFn:
        """A ``progress_fn`` for :func:`motorsynergy.rl.train` that logs every seed's row, then calls ``inner``."""

        def progress(step: int, metrics: dict[str, Any]) -> None:
            for row in metrics.get("per_seed", ()):
                if "run" in row:
                    self.log_epoch(row["run"], row)
            if inner is not None:
                inner(step, metrics)

        return progress

    def close(self) -> None:
        for backend in self.backends:
            backend.close()


#: synergy.csv's reference column names -> the names of checkpoints.csv and summary_long.csv, used as the
#: tracking tags (``synergy/SA``, ``synergy/spatial_area``, ...): one naming across tables and trackers.
TIDY_NAMES = {"Surface Area": "SA", "Spatial area": "spatial_area"}


def env_steps_by_epoch(run: Path) -> dict[int, int]:
    """``{epoch: env_steps}`` from the run's ``progress.csv`` (empty when it has none)."""
    import csv

    path = run / "progress.csv"
    if not path.is_file():
        return {}
    out = {}
    with path.open(newline="", encoding="utf-8") as handle:
        for row in csv.DictReader(handle):
            try:
                out[int(float(row["epoch"]))] = int(float(row["env_steps"]))
            except (KeyError, TypeError, ValueError):
                continue
    return out


def _epoch_of(row: Mapping[str, Any]) -> int | None:
    """The epoch of a synergy row (``Checkpoint`` is ``C<epoch>`` in synergy.csv) or progress row."""
    for key in ("Checkpoint", "epoch", "Epoch"):
        if key in row:
            try:
                value = float(str(row[key]).removeprefix("C"))
            except (TypeError, ValueError):
                return None
            return int(value) if math.isfinite(value) else None
    return None
