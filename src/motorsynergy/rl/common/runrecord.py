"""The run record: each seed's ``run.json`` (what the run is, its status, its history of commands).

``run.json`` is rewritten atomically at every change of status. Its ``history`` lists one entry per
command that trained the run (``start`` or ``resume``, the epoch it began at, the overrides it applied,
whether the replay buffer was restored), closed with the epoch and status it ended with; an existing
history is kept, so the file tells the whole story of a run that was interrupted and resumed.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from motorsynergy.errors import MotorsynergyError
from motorsynergy.fileio import atomic_write_json
from motorsynergy.rl.common.checkpoint import list_checkpoints
from motorsynergy.rl.common.provenance import history_entry, now
from motorsynergy.rundata import read_run_json

__all__ = ["RunRecord"]



class RunRecord:
    """The ``run.json`` of every seed of one training command.

    Parameters
    ----------
    runs : the run folders, one per seed
    describe : ``describe(k)`` -> the entries of seed ``k``'s run.json that the trainer knows (config,
        counters, env facts); called at every write, so counters are current
    """

    def __init__(self, runs: Sequence[Path], describe: Any) -> None:
        self.runs = list(runs)
        self.describe = describe
        self.history: list[list[dict[str, Any]]] = [[] for _ in self.runs]
        self.started_at: list[str | None] = [None for _ in self.runs]
        self._segment_open = False  # whether this command appended a history entry

    def check_fresh(self) -> None:
        """Refuse to start over a run that already has checkpoints or a progress log."""
        for run in self.runs:
            if list_checkpoints(run) or (run / "progress.csv").exists():
                raise MotorsynergyError("a run already exists here", where=str(run),
                                        fix="pass --resume to continue it, or choose another --experiment")

    def load(self) -> None:
        """Keep ``started_at`` and ``history`` of existing run.json files (refusing malformed ones)."""
        for k, run in enumerate(self.runs):
            if not (run / "run.json").is_file():
                continue
            previous = read_run_json(run)
            started = previous.get("started_at")
            self.started_at[k] = started if isinstance(started, str) else None
            history = previous.get("history", [])
            self.history[k] = [h for h in history if isinstance(h, dict)] if isinstance(history, list) else []

    def open_segment(self, **entry: Any) -> None:
        """Append this command's history entry (``event``, ``epoch``, ...) to every seed's history."""
        for history in self.history:
            history.append(history_entry(**entry))
        self._segment_open = True

    def write(self, status: str, epoch: int, **extra: Any) -> None:
        """Rewrite every seed's run.json with ``status``; a final status closes this command's entry."""
        for k, run in enumerate(self.runs):
            if self.started_at[k] is None:
                self.started_at[k] = now()
            if self._segment_open and status != "running":
                self.history[k][-1].update(ended_at=now(), end_epoch=epoch, end_status=status)
            record: Mapping[str, Any] = {**self.describe(k), "status": status, "updated_at": now(),
                                         "history": self.history[k], "started_at": self.started_at[k], **extra}
            atomic_write_json(run / "run.json", dict(record))
