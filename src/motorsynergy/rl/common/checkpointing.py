"""Checkpointing a training command: every seed's learner state, host state and (optionally) buffer.

What a checkpoint holds is everything the future of the run depends on (see ``loop.py``): the learner
state (its key included), the host counters and generators (``HostState.to_meta``), and with
``save_buffer`` the replay buffer, so a resumed run replays an uninterrupted one bit for bit on the CPU.
One checkpoint folder per seed and epoch, each written atomically (``checkpoint.write_checkpoint``).
"""

from __future__ import annotations

import shutil
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from motorsynergy.errors import MotorsynergyError
from motorsynergy.rl.common.buffer import ReplayBuffer
from motorsynergy.rl.common.checkpoint import (
    flatten_tree,
    list_checkpoints,
    read_checkpoint_meta,
    read_verified_npz,
    unflatten_like,
    write_checkpoint,
)

__all__ = ["Restored", "drop_older_buffers", "load_latest", "save_all"]


def drop_older_buffers(run: Path, keep_epoch: int) -> list[Path]:
    """Delete ``buffer.npz`` of every complete checkpoint older than ``keep_epoch`` (buffer retention "latest").

    Called only after checkpoint ``keep_epoch`` is complete, so some buffer always remains; policy,
    learner and ``meta.json`` stay (a checkpoint without its buffer resumes inexactly, and says so).
    """
    removed = []
    for epoch, folder in list_checkpoints(run):
        if epoch < keep_epoch and (folder / "buffer.npz").is_file():
            (folder / "buffer.npz").unlink()
            removed.append(folder / "buffer.npz")
    return removed


def save_all(runs: Sequence[Path], epoch: int, states: Sequence[Any], policy_field: str, metas: Sequence[dict],
             buffer: ReplayBuffer | None, keep_latest_buffer_only: bool = False) -> list[Path]:
    """Write checkpoint ``epoch`` of every seed (state ``states[k]``, meta ``metas[k]``); return the folders.

    ``buffer`` (``None``: not saved) is split by seed; ``keep_latest_buffer_only`` then drops the older
    checkpoints' buffers once this one is complete.
    """
    arrays_of_buffer = buffer.state_arrays() if buffer is not None else None
    paths = []
    for k, run in enumerate(runs):
        arrays = {"policy": flatten_tree(getattr(states[k], policy_field)), "learner": flatten_tree(states[k])}
        if arrays_of_buffer is not None:
            arrays["buffer"] = {name: (v[k : k + 1] if v.ndim >= 2 else v) for name, v in arrays_of_buffer.items()}
        paths.append(write_checkpoint(run, epoch, metas[k], arrays))
        if arrays_of_buffer is not None and keep_latest_buffer_only:
            drop_older_buffers(run, epoch)
    return paths


@dataclass
class Restored:
    """The newest checkpoint every seed has, verified and loaded (nothing applied yet)."""

    epoch: int
    folders: list[Path]
    metas: list[dict[str, Any]]
    learners: list[Any]
    buffer: dict[str, np.ndarray] | None
    """The seeds' buffers merged on the seed axis, or ``None`` when some checkpoint has none."""


def load_latest(runs: Sequence[Path], template: Any,
                check: Callable[[dict[str, Any], Path], None] | None = None) -> Restored | None:
    """Load the newest checkpoint all ``runs`` share, or ``None`` when there is none.

    ``check(meta, folder)`` is called on each seed's meta before its arrays are read (a definition
    check). Temporary folders left by a killed write (``checkpoints/.<epoch>.*.tmp``) are removed first.
    """
    for run in runs:
        for stale in (run / "checkpoints").glob(".*.tmp") if (run / "checkpoints").is_dir() else ():
            shutil.rmtree(stale, ignore_errors=True)
    per_seed = [dict(list_checkpoints(run)) for run in runs]
    common = set(per_seed[0]).intersection(*per_seed[1:]) if per_seed else set()
    if not common:
        if any(per_seed):
            raise MotorsynergyError("the seeds share no checkpoint epoch", where=str(runs[0].parent),
                                    fix="resume the seeds separately (one --seed each)")
        return None
    epoch = max(common)
    folders = [per_seed[k][epoch] for k in range(len(runs))]
    metas, learners, buffers = [], [], []
    for folder in folders:
        meta = read_checkpoint_meta(folder)
        if check is not None:
            check(meta, folder)
        learners.append(unflatten_like(template, read_verified_npz(folder, meta, "learner"),
                                       where=str(folder / "learner.npz")))
        kept = meta.get("has_buffer") and (folder / "buffer.npz").exists()  # "latest" retention drops old ones
        buffers.append(read_verified_npz(folder, meta, "buffer") if kept else None)
        metas.append(meta)
    merged = None
    if all(b is not None for b in buffers):
        if len({(int(b["size"]), int(b["pointer"])) for b in buffers}) != 1:
            raise MotorsynergyError("the seeds' buffers disagree in size", where=str(runs[0].parent))
        merged = {name: (np.concatenate([b[name] for b in buffers]) if buffers[0][name].ndim >= 2
                         else buffers[0][name]) for name in buffers[0]}
    return Restored(epoch, folders, metas, learners, merged)
