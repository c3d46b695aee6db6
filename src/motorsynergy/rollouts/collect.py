"""Deterministic rollouts of one policy: ``N`` episodes stepped together (docs/reference.md, 'Rollout collection',
'Performance terms').

Why batched: the reference ran each rollout alone with one eager policy call per
step. Here all ``N`` episodes advance in lock-step, so a step costs one jitted
policy call on an ``(N, obs_dim)`` batch plus ``N`` cheap MuJoCo steps. The batch
keeps its shape until the last episode ends (an episode that has ended keeps
feeding its last observation and is not stepped), so the policy is traced once.

Why seeded: the reference reset its envs unseeded, so no collection could be
repeated. Episode ``i`` is reset with ``reset_seeds[i]`` (recorded in the file);
the policy is deterministic and MuJoCo is deterministic, so running
:func:`rollout` again with the recorded seeds gives identical arrays. The same
seeds are used for every checkpoint of a run, so checkpoints are compared on the
same start states.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Mapping, Sequence
from typing import Any, Protocol

import gymnasium
import numpy as np

from motorsynergy.errors import MotorsynergyError
from motorsynergy.infokeys import APPLIED_ACTION, ENERGY, ORI_REWARD
from motorsynergy.rollouts.config import CollectConfig
from motorsynergy.rollouts.envs import TaskMetadata, make_env, task_metadata
from motorsynergy.rundata import Rollouts, episode_stats

__all__ = ["CollectConfig", "collect_checkpoint", "collect_policy", "reset_seeds_for", "rollout"]

#: Bumped whenever a change here alters what a collection stores; part of every rollout fingerprint.
COLLECT_FORMAT = 1

#: info entries that are never stored as per-step scalar terms (the applied action has its own array).
_NOT_INFO_TERMS = frozenset({APPLIED_ACTION})

ActFn = Callable[[np.ndarray], Any]
"""A batched deterministic policy: ``(B, obs_dim)`` observations -> ``(B, act_dim)`` actions."""


class _HasAct(Protocol):
    def act(self, observations: np.ndarray) -> Any: ...


def _env_action_fn(policy: Any) -> Callable[[np.ndarray], np.ndarray] | None:
    """The policy's map from its [-1, 1] actions to the env's bounds (``Policy.env_action``), if it has one."""
    env_action = getattr(policy, "env_action", None)
    return env_action if callable(env_action) else None


def reset_seeds_for(config: CollectConfig) -> np.ndarray:
    """The reset seed of each episode: ``seed + i`` for ``i = 0..N-1``, shape ``(N,)``.

    >>> reset_seeds_for(CollectConfig(n_episodes=3, seed=7)).tolist()
    [7, 8, 9]
    """
    return int(config.seed) + np.arange(int(config.n_episodes), dtype=np.int64)


def _as_act_fn(policy: ActFn | _HasAct) -> ActFn:
    act = getattr(policy, "act", None)
    return act if callable(act) else policy  # type: ignore[return-value]


def _is_scalar_term(value: Any) -> bool:
    return isinstance(value, (bool, int, float, np.bool_, np.integer, np.floating)) or (
        isinstance(value, np.ndarray) and value.ndim == 0 and value.dtype.kind in "biuf"
    )


def rollout(
    envs: Sequence[gymnasium.Env] | gymnasium.vector.SyncVectorEnv,
    policy: ActFn | _HasAct,
    reset_seeds: Sequence[int] | np.ndarray,
    n_steps: int,
    *,
    epoch: int = 0,
    metadata: TaskMetadata | None = None,
    policy_dtype: type = np.float32,
) -> Rollouts:
    r"""Run one deterministic episode per env, all stepped together; return their :class:`Rollouts`.

    Parameters
    ----------
    envs : sequence of gymnasium.Env of length N, or a SyncVectorEnv
        One env per episode, all of the same task (a ``SyncVectorEnv``'s own envs are used directly,
        without its auto-reset). They may be reused across calls: each is reset with its seed.
    policy : callable or object with ``act``
        Deterministic batched policy, ``(N, obs_dim) -> (N, act_dim)``; called once per step. When it
        also has ``env_action`` (:class:`motorsynergy.rl.Policy`), the env receives
        ``env_action(actions)`` (the affine map from [-1, 1] to the env's bounds used in training).
    reset_seeds : array of int, shape (N,)
        Seed passed to ``env.reset`` for each episode.
    n_steps : int
        Maximum steps per episode. An episode ends earlier when its env terminates or truncates.
    epoch : int
        Checkpoint epoch written into the result.
    metadata : TaskMetadata, optional
        Pure reward key and target speed for the statistics; read from ``envs[0]`` when omitted.
    policy_dtype : numpy dtype, default float32
        dtype of the observation batch handed to the policy. JAX policies compute in float32, and
        handing them float32 saves a conversion per call (a third of the call's cost). Observations
        are stored as the env returned them (float64).

    Returns
    -------
    Rollouts
        ``actions`` (N, L, D) raw policy outputs; ``applied_actions`` (N, L, D') from
        ``info["applied_action"]`` where the env provides it (D' = the body's joints, which differs from D
        in synergy space), else the action sent to ``step``
        (``env_action(a)``, or ``a`` clipped to the action space); ``observations`` (N, L, O)
        after each step; ``info[key]`` (N, L) for every scalar info term, plus ``reward`` (the
        value ``step`` returned) unless info has one; ``lengths`` (N,); ``reset_seeds`` (N,); ``stats`` from
        :func:`motorsynergy.rundata.episode_stats` when the env reports ``ori_reward`` and
        ``energy``. ``L`` is the longest episode; entries past an episode's end are NaN.

    Notes
    -----
    Per-step statistics follow docs/reference.md, 'Performance terms': for episode :math:`e` of length :math:`L_e`,
    :math:`P_e = \sum_{t<L_e} r^{ori}_t + L_e v^*` and :math:`E_e = \sum_{t<L_e} \text{energy}_t`.
    """
    env_list, seeds = _checked_inputs(envs, reset_seeds, n_steps)
    n = len(env_list)
    act_fn = _as_act_fn(policy)
    to_env = _env_action_fn(policy)
    space = env_list[0].action_space
    low, high = np.asarray(space.low, dtype=np.float64), np.asarray(space.high, dtype=np.float64)
    first = [env.reset(seed=int(seed))[0] for env, seed in zip(env_list, seeds, strict=True)]
    obs = np.stack([np.asarray(o, dtype=np.float64).ravel() for o in first])  # (N, O)
    record = _Recorder(n, int(n_steps), obs.shape[1], int(np.prod(space.shape)))
    running = np.ones(n, dtype=bool)
    for t in range(int(n_steps)):
        batch = np.asarray(act_fn(obs.astype(policy_dtype)))  # TRY NOT TO MODIFY: one batched call per step
        record.check_batch(batch)
        sent = np.clip(batch, low, high) if to_env is None else np.asarray(to_env(batch), dtype=np.float64)
        for i in np.flatnonzero(running):
            next_obs, reward, terminated, truncated, info = env_list[i].step(sent[i])
            obs[i] = np.asarray(next_obs, dtype=np.float64).ravel()
            record.step(i, t, obs[i], batch[i], sent[i], reward, info)
            if terminated or truncated:
                running[i] = False
                record.lengths[i] = t + 1
        if not running.any():
            break
    record.lengths[running] = int(n_steps)
    meta = metadata if metadata is not None else task_metadata(env_list[0])
    return record.rollouts(int(epoch), seeds, meta)


def _checked_inputs(envs: Any, reset_seeds: Any, n_steps: int) -> tuple[list[gymnasium.Env], np.ndarray]:
    """The envs as a list (a ``SyncVectorEnv``'s own envs) and one int64 reset seed per env."""
    env_list = list(getattr(envs, "envs", envs))
    seeds = np.asarray(reset_seeds, dtype=np.int64)
    n = len(env_list)
    if seeds.shape != (n,):
        raise MotorsynergyError(
            f"reset_seeds must have one seed per env, shape ({n},); got shape {seeds.shape}",
            where="rollout(reset_seeds=...)",
            fix="pass as many seeds as envs",
        )
    if n == 0 or int(n_steps) < 1:
        raise MotorsynergyError(
            f"need at least one env and one step, got {n} envs and n_steps={n_steps}", where="rollout"
        )
    return env_list, seeds


class _Recorder:
    """The arrays of N episodes of at most ``n_steps``, filled one env step at a time (NaN past an end)."""

    def __init__(self, n: int, n_steps: int, obs_dim: int, n_joints: int) -> None:
        self.n, self.n_steps, self.obs_dim, self.n_joints = n, n_steps, obs_dim, n_joints
        self.observations = np.full((n, n_steps, obs_dim), np.nan)
        self.actions: np.ndarray | None = None  # (n, n_steps, n_joints), dtype of the policy output
        self.applied: np.ndarray | None = None  # (n, n_steps, joints of the body), sized at the first step
        self.info_terms: dict[str, np.ndarray] = {}  # key -> (n, n_steps)
        self.skipped: set[str] = set(_NOT_INFO_TERMS)
        self.lengths = np.zeros(n, dtype=np.int64)

    def check_batch(self, batch: np.ndarray) -> None:
        """The first batch sizes the action array; a policy of the wrong shape is refused."""
        if self.actions is not None:
            return
        if batch.shape != (self.n, self.n_joints):
            raise MotorsynergyError(
                f"policy returned actions of shape {batch.shape}, expected ({self.n}, {self.n_joints}) "
                f"for {self.n} observations of shape ({self.obs_dim},)",
                where="rollout(policy=...)",
                fix="the policy must map (B, obs_dim) observations to (B, act_dim) actions",
            )
        dtype = batch.dtype if batch.dtype.kind == "f" else np.float64
        self.actions = np.full((self.n, self.n_steps, self.n_joints), np.nan, dtype=dtype)

    def step(self, i: int, t: int, obs: np.ndarray, action: np.ndarray, sent: np.ndarray, reward: float,
             info: Mapping[str, Any]) -> None:
        """Episode ``i``'s step ``t``: its observation after the step, actions, and every scalar info term."""
        assert self.actions is not None
        self.observations[i, t] = obs
        self.actions[i, t] = action
        applied_action = info.get(APPLIED_ACTION)
        value = sent if applied_action is None else np.asarray(applied_action).ravel()
        if self.applied is None:  # a synergy-space env applies more joint actions than it takes
            self.applied = np.full((self.n, self.n_steps, value.shape[0]), np.nan)
        self.applied[i, t] = value
        for key, term in info.items():
            if key in self.skipped:
                continue
            column = self.info_terms.get(key)
            if column is None:
                if not _is_scalar_term(term):
                    self.skipped.add(key)
                    continue
                column = self.info_terms[key] = np.full((self.n, self.n_steps), np.nan)
            column[i, t] = term
        if "reward" not in info:
            column = self.info_terms.get("reward")
            if column is None:
                column = self.info_terms["reward"] = np.full((self.n, self.n_steps), np.nan)
            column[i, t] = reward

    def rollouts(self, epoch: int, seeds: np.ndarray, meta: TaskMetadata) -> Rollouts:
        """The recorded episodes cut to the longest, with their statistics."""
        longest = int(self.lengths.max())
        assert self.actions is not None and self.applied is not None
        info_out = {key: value[:, :longest] for key, value in self.info_terms.items()}
        stats: dict[str, float] = {}
        if ORI_REWARD in info_out and ENERGY in info_out:
            pure_key = meta.pure_key if meta.pure_key in info_out else None
            stats = episode_stats(info_out, self.lengths, pure_key=pure_key, speed_offset=meta.speed_offset)
        return Rollouts(actions=self.actions[:, :longest], applied_actions=self.applied[:, :longest],
                        observations=self.observations[:, :longest], lengths=self.lengths, epoch=epoch,
                        reset_seeds=seeds, info=info_out, stats=stats)


def collect_policy(
    policy: ActFn | _HasAct,
    env_id: str,
    env_kwargs: Mapping[str, Any] | None = None,
    config: CollectConfig | None = None,
    *,
    epoch: int = 0,
    envs: Sequence[gymnasium.Env] | None = None,
    reset_seeds: Sequence[int] | np.ndarray | None = None,
) -> Rollouts:
    """Collect ``config.n_episodes`` deterministic rollouts of ``policy`` on ``env_id``.

    ``envs`` (N envs of that id) may be passed to reuse them across checkpoints; otherwise N envs are
    built and closed here. ``reset_seeds`` overrides the seeds of ``config`` (to repeat a recorded
    collection exactly, pass the ``reset_seeds`` of its file).
    """
    config = config or CollectConfig()
    seeds = reset_seeds_for(config) if reset_seeds is None else np.asarray(reset_seeds, dtype=np.int64)
    own = envs is None
    env_list = [make_env(env_id, env_kwargs) for _ in range(len(seeds))] if own else list(envs)
    try:
        return rollout(env_list, policy, seeds, config.n_steps, epoch=epoch)
    finally:
        if own:
            for env in env_list:
                env.close()


def collect_checkpoint(
    checkpoint_dir: str | os.PathLike[str],
    config: CollectConfig | None = None,
    *,
    envs: Sequence[gymnasium.Env] | None = None,
    reset_seeds: Sequence[int] | np.ndarray | None = None,
) -> Rollouts:
    """Load the policy of one checkpoint (:func:`motorsynergy.rl.load_policy`) and collect its rollouts."""
    from motorsynergy.rl import load_policy

    policy = load_policy(checkpoint_dir)
    return collect_policy(
        policy,
        policy.env_id,
        policy.env_kwargs,
        config,
        epoch=int(policy.epoch),
        envs=envs,
        reset_seeds=reset_seeds,
    )
