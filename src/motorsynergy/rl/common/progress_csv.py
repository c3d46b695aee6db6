"""``progress.csv``: one row per epoch, rewritten atomically after each epoch.

Columns (flat, prefixed names such as ``train/alpha``): counters and timings first, then the
training and evaluation returns, then the mean of each learner metric over the epoch::

    epoch, env_steps, train_steps, wall_time_s, time/epoch_s, time/eval_s, train/sps,
    train/return, train/episodes, eval/return_mean, eval/return_std, eval/ori_return_mean (P),
    eval/energy_mean (E), eval/length_mean, train/<metric> ...

``train/return`` is the mean return of the training episodes that ended during the epoch
(``train/episodes`` of them; an episode ends at the env's own end or at the epoch end).
``eval/*`` are over the deterministic evaluation episodes run after the epoch.
``eval/ori_return_mean`` and ``eval/energy_mean`` are the means over the evaluation episodes
of the per-episode sums of ``info['ori_reward']`` and ``info['energy']`` (NaN when the env
does not report them).
"""

from __future__ import annotations

import csv
import io
import math
import os
import sys
from collections.abc import Sequence
from pathlib import Path

from motorsynergy.errors import MotorsynergyError
from motorsynergy.fileio import atomic_write_text

__all__ = ["BASE_COLUMNS", "ProgressLog"]

BASE_COLUMNS = (
    "epoch", "env_steps", "train_steps", "wall_time_s", "time/epoch_s", "time/eval_s", "train/sps",
    "train/return", "train/episodes", "eval/return_mean", "eval/return_std", "eval/ori_return_mean",
    "eval/energy_mean", "eval/length_mean",
)


def _format(value: object) -> str:
    if isinstance(value, float):
        return "nan" if math.isnan(value) else repr(value)
    return str(value)


class ProgressLog:
    """The rows of one run's ``progress.csv``; :meth:`append` rewrites the file atomically."""

    def __init__(self, path: str | os.PathLike[str], metric_names: Sequence[str]) -> None:
        self.path = Path(path)
        self.columns = [*BASE_COLUMNS, *(f"train/{m}" for m in metric_names)]
        self.rows: list[dict[str, str]] = []

    def keep_until(self, epoch: int) -> None:
        """Load the existing file and keep the rows of epochs ``<= epoch`` (used on resume).

        The file must hold the rows of epochs 1..``epoch`` in order under the header this log
        writes; anything else (a replaced or truncated file, a garbage row) raises
        :class:`MotorsynergyError` naming the file and line, rather than silently dropping the
        learning curve. A missing file is allowed only when ``epoch == 0``.
        """
        fix = ("restore progress.csv from a backup; or, to continue without the earlier learning curve, "
               f"move it away and resume again (it then restarts at epoch {epoch + 1})")
        if not self.path.is_file():
            if epoch > 0:
                print(f"motorsynergy: warning: {self.path} is missing; the learning curve restarts at epoch "
                      f"{epoch + 1}", file=sys.stderr)
            return
        try:
            with open(self.path, newline="", encoding="utf-8") as handle:
                reader = csv.reader(handle)
                header = next(reader, None)
                if header is None or header[: len(BASE_COLUMNS)] != list(BASE_COLUMNS):
                    raise MotorsynergyError(f"line 1: not a progress.csv header (found {str(header)[:80]})",
                                            where=str(self.path), fix=fix)
                rows = []
                for line, values in enumerate(reader, start=2):
                    if len(values) != len(header) or not values[0].isdigit():
                        raise MotorsynergyError(f"line {line}: malformed row {str(values)[:80]}",
                                                where=str(self.path), fix=fix)
                    if int(values[0]) != len(rows) + 1:
                        raise MotorsynergyError(f"line {line}: epoch {values[0]}, expected {len(rows) + 1}",
                                                where=str(self.path), fix=fix)
                    rows.append(dict(zip(header, values, strict=True)))
        except UnicodeDecodeError as exc:
            raise MotorsynergyError(f"not a text file ({exc})", where=str(self.path), fix=fix) from exc
        except csv.Error as exc:
            raise MotorsynergyError(f"not a CSV file ({exc})", where=str(self.path), fix=fix) from exc
        if len(rows) < epoch:
            raise MotorsynergyError(f"holds epochs 1..{len(rows)}, but the checkpoint resumed is at epoch {epoch}",
                                    where=str(self.path), fix=fix)
        self.rows = rows[:epoch]

    def append(self, row: dict[str, object]) -> None:
        self.rows.append({k: _format(row.get(k, float("nan"))) for k in self.columns})
        out = io.StringIO()
        writer = csv.DictWriter(out, fieldnames=self.columns, extrasaction="ignore", lineterminator="\n")
        writer.writeheader()
        writer.writerows(self.rows)
        atomic_write_text(self.path, out.getvalue())
