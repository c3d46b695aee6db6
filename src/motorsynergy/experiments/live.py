"""Live synergy: each checkpoint's rollouts and synergy metrics, computed in the training process.

``train --live-synergy`` passes :class:`LiveSynergy` as the trainer's ``checkpoint_fn``. Right after a
checkpoint is written, for every seed's run it

1. collects the checkpoint's deterministic rollouts with the collect stage itself
   (:func:`motorsynergy.experiments.collect.collect_run` for that one epoch): the same
   ``rollouts/<epoch>.npz`` and the same manifest record, so a later ``collect`` or ``run`` skips it;
2. analyses them with the reference rules (:func:`motorsynergy.synergy.analyze_checkpoint`, the run's
   analysis settings) and appends one row to ``<run>/synergy_live.csv``, the sibling of ``progress.csv``
   (columns :data:`LIVE_COLUMNS`: epoch, then those of ``synergy.csv``);
3. sends the row to the tracking backends (``--log``) as ``synergy/<column>`` at that epoch.

The rows equal those of ``synergy.csv`` written later by a separate ``collect`` + ``analyze``, bit for bit
(``tests/experiments/test_live_synergy.py``), with one documented exception: with the distance window and episodes
of at most 300 steps, the reference carries the window length over from the *next* checkpoint, which a
live row cannot know; the live row then uses the settings' initial length.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from motorsynergy.experiments.analyze import resolve_settings
from motorsynergy.experiments.collect import collect_run
from motorsynergy.experiments.progress import Progress
from motorsynergy.rollouts import CollectConfig
from motorsynergy.rundata import load_rollouts, rollout_path
from motorsynergy.synergy import SYNERGY_COLUMNS, analyze_checkpoint, performance_indices
from motorsynergy.synergy.tables import read_csv, write_csv

__all__ = ["LIVE_COLUMNS", "LIVE_TABLE", "LiveSynergy", "live_row"]

LIVE_TABLE = "synergy_live.csv"
LIVE_COLUMNS = ("epoch", *SYNERGY_COLUMNS)


def live_row(run: str | Path, epoch: int, settings: Any) -> dict[str, Any]:
    """The ``synergy.csv`` row of ``run``'s checkpoint ``epoch`` from its rollout file (plus ``epoch``)."""
    path = rollout_path(run, epoch)
    rollouts = load_rollouts(path)
    result = analyze_checkpoint(rollouts, settings, None, where=str(path))
    stats = rollouts.stats
    indices = performance_indices(
        float(stats["ori_return_mean"]), float(stats["energy_mean"]), float(stats.get("pure_return_mean", "nan"))
    )
    return {
        "epoch": epoch,
        "Checkpoint": f"C{epoch}",
        "Surface Area": result.spatiotemporal.area("reference"),
        **indices,
        "Spatial area": result.spatial.area("reference"),
    }


class LiveSynergy:
    """A ``checkpoint_fn`` for :func:`motorsynergy.rl.train`: collect + analyse every new checkpoint.

    Parameters
    ----------
    config : CollectConfig, optional
        Episodes, steps and reset seeds (default: the collect stage's, 10 x 1000).
    tracking : Tracking, optional
        Backends that receive each row (``log_synergy``).
    progress : Progress, optional
        Where the collect stage reports (default: silent).
    """

    def __init__(self, config: CollectConfig | None = None, *, tracking: Any = None,
                 progress: Progress | None = None) -> None:
        self.config = config or CollectConfig()
        self.tracking = tracking
        self.progress = progress or Progress(None)
        self.seconds = 0.0
        """Time spent in live synergy so far (collect + analyse), for the overhead report."""

    def __call__(self, epoch: int, checkpoint_dirs: Sequence[Path]) -> None:
        started = time.perf_counter()
        for checkpoint in checkpoint_dirs:
            run = Path(checkpoint).parent.parent  # <run>/checkpoints/<epoch>
            collect_run(run, self.config, epochs=[epoch], progress=self.progress)
            row = live_row(run, epoch, resolve_settings(run))
            table = run / LIVE_TABLE
            rows = [r for r in read_csv(table) if r["epoch"] != str(epoch)] if table.is_file() else []
            write_csv(table, LIVE_COLUMNS, [*rows, row])
            if self.tracking is not None:
                self.tracking.log_synergy(run, [row])
        self.seconds += time.perf_counter() - started
