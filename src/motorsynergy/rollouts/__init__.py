"""Deterministic, vectorised evaluation of checkpoints (reference section A).

``N`` episodes are stepped together: one batched policy call per step over ``N``
environments, each episode reset with a recorded seed, so that a collection can
be repeated bit for bit. The result is a :class:`motorsynergy.rundata.Rollouts`
(raw policy actions, applied actions, observations, every scalar ``info`` term,
lengths, reset seeds and episode statistics), written by
:func:`motorsynergy.rundata.save_rollouts`.

* :func:`rollout` — the loop itself, for any batched policy and list of envs.
* :func:`collect_checkpoint` — load a checkpoint's policy (``motorsynergy.rl``),
  build its env, run :func:`rollout`.
* :func:`make_env` / :func:`task_metadata` — build an env from its id and read
  the analysis metadata a task exposes (pure reward key, target speed).

Which checkpoints to collect, skipping those already collected, lives one layer
up, in :mod:`motorsynergy.experiments`.
"""

from __future__ import annotations

from motorsynergy._lazy import lazy_attributes

#: name -> module: loaded on first use, so that ``CollectConfig`` is cheap to import (command-line help).
_WHERE = {
    "CollectConfig": "config",
    "collect_checkpoint": "collect",
    "collect_policy": "collect",
    "reset_seeds_for": "collect",
    "rollout": "collect",
    "TaskMetadata": "envs",
    "make_env": "envs",
    "task_metadata": "envs",
}

__all__ = [
    "CollectConfig",
    "TaskMetadata",
    "collect_checkpoint",
    "collect_policy",
    "make_env",
    "reset_seeds_for",
    "rollout",
    "task_metadata",
]


__getattr__ = lazy_attributes(__name__, _WHERE)
