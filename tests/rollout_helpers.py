"""Shared pieces for the rollout and pipeline tests (no tests here).

``CheetahTerms`` turns Gymnasium's HalfCheetah-v5 into an env that speaks the tasks contract:
``info`` gains ``ori_reward`` (reference HalfCheetah: :math:`v_x - 0.1 \\sum a_i^2`, which is
Gymnasium's ``reward_forward + reward_ctrl``), ``energy`` (:math:`\\sum_i |a_i| |\\Delta\\theta_i|`
over the six actuated joints) and ``applied_action``; ``unwrapped.task_info`` names the pure term.
"""

from __future__ import annotations

from dataclasses import dataclass

import gymnasium
import jax
import jax.numpy as jnp
import numpy as np


@dataclass(frozen=True)
class FakeTaskInfo:
    pure_reward_key: str | None = "reward_forward"
    target_speed: float | None = None
    analysis_agent: str | None = "HC"


class CheetahTerms(gymnasium.Wrapper):
    """HalfCheetah-v5 with the contract's info terms (see the module docstring)."""

    def __init__(self, env: gymnasium.Env, target_speed: float | None = None) -> None:
        super().__init__(env)
        self.env.unwrapped.task_info = FakeTaskInfo(target_speed=target_speed)

    def step(self, action):
        qpos = self.env.unwrapped.data.qpos
        before = qpos[3:].copy()
        applied = np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0)
        obs, reward, terminated, truncated, info = self.env.step(applied)
        after = self.env.unwrapped.data.qpos[3:]
        info = dict(info)
        info["ori_reward"] = info["reward_forward"] + info["reward_ctrl"]
        info["energy"] = float(np.sum(np.abs(applied) * np.abs(after - before)))
        info["applied_action"] = applied
        info["not_a_scalar"] = np.zeros(3)  # vector info entries are not stored as per-step terms
        return obs, reward, terminated, truncated, info


def make_cheetah(max_steps: int = 1000, target_speed: float | None = None) -> gymnasium.Env:
    return CheetahTerms(gymnasium.make("HalfCheetah-v5", max_episode_steps=max_steps), target_speed)


#: A Gymnasium id for CheetahTerms, so the rl layer can train on it through gymnasium.make.
TEST_ENV_ID = "MotorsynergyTestCheetah-v0"


def register_test_env() -> str:
    if TEST_ENV_ID not in gymnasium.registry:
        gymnasium.register(id=TEST_ENV_ID, entry_point=make_cheetah)
    return TEST_ENV_ID


def mlp_policy(obs_dim: int = 17, act_dim: int = 6, hidden: int = 16, seed: int = 0, scale: float = 1.0):
    """A jitted, batched tanh-MLP (random weights), like a loaded checkpoint's ``act``."""
    keys = jax.random.split(jax.random.PRNGKey(seed), 3)
    w1 = jax.random.normal(keys[0], (obs_dim, hidden)) / np.sqrt(obs_dim)
    w2 = jax.random.normal(keys[1], (hidden, hidden)) / np.sqrt(hidden)
    w3 = jax.random.normal(keys[2], (hidden, act_dim)) / np.sqrt(hidden)

    @jax.jit
    def act(obs):
        h = jax.nn.relu(jnp.asarray(obs, jnp.float32) @ w1)
        h = jax.nn.relu(h @ w2)
        return scale * jnp.tanh(h @ w3)

    return act


def rowwise_policy(obs):
    """A batched policy whose rows are computed elementwise, so a row never depends on the batch size."""
    obs = np.asarray(obs, dtype=np.float64)
    return np.tanh(0.7 * obs[:, 2:8] - 0.3 * obs[:, 11:17])


def assert_same_rollout_arrays(x, y, *, equal_nan: bool = True) -> None:
    """Two ``Rollouts`` hold the same arrays, bit for bit (``equal_nan``: NaNs, past an episode's end, match)."""
    for name in ("actions", "applied_actions", "observations", "lengths", "reset_seeds"):
        np.testing.assert_array_equal(getattr(x, name), getattr(y, name))
    assert x.info.keys() == y.info.keys()
    assert all(np.array_equal(x.info[k], y.info[k], equal_nan=equal_nan) for k in x.info)


def assert_same_rollouts(a, b, epochs) -> None:
    """The rollout files of run folders ``a`` and ``b`` hold the same arrays at each of ``epochs``, bit for bit."""
    from motorsynergy.rundata import load_rollouts, rollout_path

    for epoch in epochs:
        assert_same_rollout_arrays(load_rollouts(rollout_path(a, epoch)), load_rollouts(rollout_path(b, epoch)))
