"""Build the environment a checkpoint was trained on, and read what analysis needs from it.

Every env is built by the one env factory, :func:`motorsynergy.rl.common.envs.make_env`, which training
uses too (``motorsynergy.tasks.make``: motorsynergy ids such as ``"HalfCheetah-Energy0-v0"``, family names
with overrides, and any id in Gymnasium's registry such as ``"HalfCheetah-v5"``). Plain Gymnasium envs
carry no ``task_info``, and their episode statistics need the ``ori_reward`` and ``energy`` info terms
they lack (then no statistics are stored).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import gymnasium

__all__ = ["TaskMetadata", "make_env", "task_metadata"]


@dataclass(frozen=True)
class TaskMetadata:
    """What the episode statistics of :func:`motorsynergy.rundata.episode_stats` need from a task."""

    pure_key: str | None
    """info key of the pure task term summed into PP (``"reward_forward"``, ...), or None."""
    speed_offset: float
    """target speed v* of speed tasks, added per step to P and PP (docs/reference.md, 'Performance terms'); 0
    otherwise."""


def make_env(env_id: str, env_kwargs: Mapping[str, Any] | None = None) -> gymnasium.Env:
    """The one env factory, :func:`motorsynergy.rl.common.envs.make_env` (``tasks.make``, then Gymnasium;
    the spaces checked): rollouts build exactly the env that training built from the same id and kwargs."""
    from motorsynergy.rl.common.envs import make_env as make

    return make(env_id, dict(env_kwargs or {}))


def task_metadata(env: gymnasium.Env) -> TaskMetadata:
    """Read ``env.unwrapped.task_info`` (motorsynergy tasks); plain Gymnasium envs give (None, 0)."""
    info = getattr(env.unwrapped, "task_info", None)
    if info is None:
        return TaskMetadata(pure_key=None, speed_offset=0.0)
    speed = getattr(info, "target_speed", None)
    return TaskMetadata(pure_key=getattr(info, "pure_reward_key", None), speed_offset=float(speed or 0.0))
