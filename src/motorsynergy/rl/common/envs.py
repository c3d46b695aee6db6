"""Making environments (the rl layer knows no body: it asks the tasks layer's resolver).

``make_env(env_id, env_kwargs)`` goes through ``motorsynergy.tasks.make``, the one env resolver
(motorsynergy ids, family names with overrides such as ``joints``, and plain Gymnasium ids), so
training builds exactly the env that rollouts and the commands build from the same id.
Actions are always exchanged in [-1, 1] and mapped to the env's bounds here, as the
reference's ``NormalizeActionWrapper`` did (affine map, then clip).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import gymnasium
import numpy as np

from motorsynergy.errors import MotorsynergyError

__all__ = ["RECORDED_TASK_INFO", "EnvShape", "describe_env", "env_metadata", "make_env", "reset_seed",
           "to_env_action"]


def _tasks_make() -> Any:
    """``motorsynergy.tasks.make`` (the one env resolver), or ``None`` when the tasks layer is not installed."""
    try:
        from motorsynergy.tasks import make
    except ModuleNotFoundError as exc:
        if exc.name not in ("motorsynergy.tasks", "motorsynergy"):
            raise  # a missing dependency inside the tasks layer is a real error
        return None
    return make


def make_env(env_id: str, env_kwargs: dict[str, Any] | None = None) -> gymnasium.Env:
    """Build one environment; the action space must be a bounded 1-D Box, the observation a 1-D Box."""
    make = _tasks_make()
    if make is not None:
        env = make(env_id, **(env_kwargs or {}))
    elif env_id in gymnasium.registry:
        env = gymnasium.make(env_id, **(env_kwargs or {}))
    else:
        raise MotorsynergyError(f"unknown environment id {env_id!r}", where="--env",
                                fix="use a Gymnasium id, or install motorsynergy's tasks layer")
    act, obs = env.action_space, env.observation_space
    if not isinstance(act, gymnasium.spaces.Box) or len(act.shape) != 1 or not np.all(np.isfinite(act.low)):
        raise MotorsynergyError(f"action space must be a bounded 1-D Box, got {act}", where=env_id,
                                fix="SAC/TD3 need continuous bounded actions")
    if not isinstance(obs, gymnasium.spaces.Box) or len(obs.shape) != 1:
        raise MotorsynergyError(f"observation space must be a 1-D Box, got {obs}", where=env_id,
                                fix="flatten the observation with gymnasium.wrappers.FlattenObservation")
    return env


@dataclass(frozen=True)
class EnvShape:
    """What the learner needs to know about an env: its dimensions and action bounds."""

    obs_dim: int
    act_dim: int
    action_low: tuple[float, ...]
    action_high: tuple[float, ...]


#: Fields of an env's ``unwrapped.task_info`` (motorsynergy tasks) that training records in run.json; the
#: learner itself uses none of them. ``analysis_agent`` names the synergy settings the analysis will use;
#: ``target_speed`` (v*, or None) turns the evaluation's summed ``ori_reward`` into the papers' P = sum + L v*.
RECORDED_TASK_INFO = ("analysis_agent", "target_speed")


def describe_env(env: gymnasium.Env) -> EnvShape:
    """Dimensions and bounds of ``env``."""
    return EnvShape(
        obs_dim=int(env.observation_space.shape[0]),
        act_dim=int(env.action_space.shape[0]),
        action_low=tuple(float(x) for x in env.action_space.low),
        action_high=tuple(float(x) for x in env.action_space.high),
    )


def env_metadata(env: gymnasium.Env) -> dict[str, Any]:
    """The :data:`RECORDED_TASK_INFO` fields of ``env`` (``None`` for an env without ``task_info``)."""
    task_info = getattr(env.unwrapped, "task_info", None)
    return {name: getattr(task_info, name, None) for name in RECORDED_TASK_INFO}


def to_env_action(action: np.ndarray, spec: EnvShape) -> np.ndarray:
    r"""Map a policy action :math:`a \in [-1, 1]` to the env bounds: :math:`l + (a + 1)(h - l)/2`, clipped.

    >>> spec = EnvShape(obs_dim=3, act_dim=2, action_low=(-2.0, 0.0), action_high=(2.0, 1.0))
    >>> to_env_action(np.array([0.5, -1.0]), spec)
    array([1., 0.])
    >>> to_env_action(np.array([1.5, 3.0]), spec)  # out of range: clipped to the bounds
    array([2., 1.])
    """
    low, high = np.asarray(spec.action_low), np.asarray(spec.action_high)
    return np.clip(low + (np.asarray(action, np.float64) + 1.0) * 0.5 * (high - low), low, high)


def reset_seed(seed: int, stream: int, counter: int) -> int:
    """A deterministic env reset seed for episode ``counter`` of ``stream`` (0 train, 1 eval) of a run seed.

    Every reset is seeded, so an episode never depends on how many resets came before in
    this process: a resumed run replays exactly the episodes of an uninterrupted one.

    >>> reset_seed(1, 0, 5) == reset_seed(1, 0, 5) != reset_seed(1, 1, 5)
    True
    """
    return int(np.random.SeedSequence([int(seed), int(stream), int(counter)]).generate_state(1)[0])
