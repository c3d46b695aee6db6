"""``load_policy``: a trained deterministic policy from a checkpoint, without any training state."""

from __future__ import annotations

import functools
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from motorsynergy.errors import MotorsynergyError
from motorsynergy.rl.common.checkpoint import read_checkpoint_meta, read_verified_npz, unflatten_like
from motorsynergy.rl.registry import get_algorithm

__all__ = ["Policy", "load_policy"]


@dataclass(frozen=True)
class Policy:
    """A deterministic policy: ``act(obs (B, obs_dim)) -> actions (B, act_dim)`` in [-1, 1].

    The actions are in the normalised space the learner used; ``action_low``/``action_high``
    are the env bounds they map to (affine, as in training). For every paper env the bounds
    are [-1, 1] and the map is the identity.
    """

    env_id: str
    env_kwargs: dict[str, Any]
    algo: str
    epoch: int
    obs_dim: int
    act_dim: int
    action_low: np.ndarray
    action_high: np.ndarray
    params: Any = field(repr=False)
    _apply: Any = field(repr=False)

    def act(self, observations: np.ndarray | jax.Array) -> jax.Array:
        """Deterministic actions for a batch of observations (jitted).

        A numpy batch goes to the jitted function as it is: converting it with ``jnp.asarray``
        first costs a separate dispatch (measured 125 vs 72 µs per call for a batch of 10, 256×256 SAC).
        """
        obs = observations.astype(np.float32, copy=False) if isinstance(observations, np.ndarray) else (
            jnp.asarray(observations, jnp.float32))
        if obs.ndim != 2 or obs.shape[1] != self.obs_dim:
            raise MotorsynergyError(f"observations must be (B, {self.obs_dim}), got {tuple(obs.shape)}",
                                    where="Policy.act", fix="add a batch axis with obs[None]")
        return self._apply(self.params, obs)

    def env_action(self, actions: np.ndarray) -> np.ndarray:
        """Map policy actions in [-1, 1] to the env's bounds (what training sent to ``env.step``)."""
        return np.clip(self.action_low + (np.asarray(actions) + 1.0) * 0.5 * (self.action_high - self.action_low),
                       self.action_low, self.action_high)


def _policy_program(algorithm: Any, config: Any, obs_dim: int, act_dim: int) -> tuple[Any, Any]:
    """The jitted deterministic policy and its parameter template (shapes only) for one learner shape.

    Why cached: a run's checkpoints share one shape, and a fresh ``jax.jit`` per checkpoint traced and
    loaded the same program again for each of them (46 vs 4 ms a load, benchmarks/bench_collect.py).
    The key is exact: the registered algorithm itself and its frozen config dataclass. A config that does
    not hash (an added algorithm's, with a list field) gets a fresh program each time, as before.
    """
    try:
        hash(config)
    except TypeError:
        return _build_policy_program(algorithm, config, obs_dim, act_dim)
    return _cached_policy_program(algorithm, config, obs_dim, act_dim)


def _build_policy_program(algorithm: Any, config: Any, obs_dim: int, act_dim: int) -> tuple[Any, Any]:
    apply, module = algorithm.make_policy_apply(config, act_dim)
    # shapes only: initialising the network for real compiles a few dozen tiny programs (about a second)
    template = jax.eval_shape(module.init, jax.random.PRNGKey(0), jnp.zeros((1, obs_dim)))
    return jax.jit(apply), template


_cached_policy_program = functools.lru_cache(maxsize=16)(_build_policy_program)


def load_policy(checkpoint_dir: str | os.PathLike[str]) -> Policy:
    """Load the policy of one checkpoint folder (``<run>/checkpoints/<epoch:06d>``).

    Checkpoints of the same learner shape share one jitted program (:func:`_policy_program`).
    """
    folder = Path(checkpoint_dir)
    meta = read_checkpoint_meta(folder)
    algorithm = get_algorithm(meta["algo"])
    config = algorithm.config_type.from_dict(meta["algo_config"])
    obs_dim, act_dim = int(meta["obs_dim"]), int(meta["act_dim"])
    apply, template = _policy_program(algorithm, config, obs_dim, act_dim)
    params = unflatten_like(template, read_verified_npz(folder, meta, "policy"), where=str(folder / "policy.npz"))
    return Policy(env_id=meta["env_id"], env_kwargs=dict(meta.get("env_kwargs", {})), algo=meta["algo"],
                  epoch=int(meta["epoch"]), obs_dim=obs_dim, act_dim=act_dim,
                  action_low=np.asarray(meta["action_low"], np.float64),
                  action_high=np.asarray(meta["action_high"], np.float64),
                  params=jax.tree.map(jnp.asarray, params), _apply=apply)
