"""The TD3 learner state and its pure update step (losses in :mod:`motorsynergy.rl.td3.losses`).

Per step: critic step; actor step every step (reference variant) or every ``policy_delay``
steps (standard); Polyak update of both targets every ``target_update_interval`` steps.
"""

from __future__ import annotations

from collections.abc import Callable

import flax
import jax
import jax.numpy as jnp
import optax

from motorsynergy.rl.common.buffer import Batch
from motorsynergy.rl.common.networks import MLP, TwinQ
from motorsynergy.rl.td3.config import TD3Config
from motorsynergy.rl.td3.losses import actor_loss, critic_loss, noisy

__all__ = ["TD3State", "init_state", "make_explore", "make_policy_apply", "make_update"]


@flax.struct.dataclass
class TD3State:
    """Everything TD3 changes while it learns (one pytree)."""

    policy_params: dict
    target_policy_params: dict
    critic_params: dict
    target_critic_params: dict
    policy_opt: optax.OptState
    critic_opt: optax.OptState
    step: jax.Array  # () int32
    key: jax.Array  # (2,) uint32


def _nets(config: TD3Config, act_dim: int) -> tuple[MLP, TwinQ]:
    return MLP(config.hidden, act_dim, config.matmul_dtype), TwinQ(config.hidden, config.matmul_dtype)


def _optimizers(config: TD3Config) -> tuple[optax.GradientTransformation, optax.GradientTransformation]:
    return optax.adam(config.actor_lr, eps=config.adam_eps), optax.adam(config.critic_lr, eps=config.adam_eps)


def init_state(config: TD3Config, obs_dim: int, act_dim: int, key: jax.Array) -> TD3State:
    """Fresh Glorot-uniform parameters, targets equal to them, Adam states."""
    policy, critic = _nets(config, act_dim)
    key, k_pi, k_q = jax.random.split(key, 3)
    obs, act = jnp.zeros((1, obs_dim)), jnp.zeros((1, act_dim))
    policy_params, critic_params = policy.init(k_pi, obs), critic.init(k_q, obs, act)
    opt_pi, opt_q = _optimizers(config)
    return TD3State(policy_params=policy_params, target_policy_params=jax.tree.map(jnp.copy, policy_params),
                    critic_params=critic_params, target_critic_params=jax.tree.map(jnp.copy, critic_params),
                    policy_opt=opt_pi.init(policy_params), critic_opt=opt_q.init(critic_params),
                    step=jnp.zeros((), jnp.int32), key=key)


def make_update(config: TD3Config, act_dim: int) -> Callable[[TD3State, Batch, jax.Array],
                                                            tuple[TD3State, dict[str, jax.Array]]]:
    """The pure update ``(state, batch, key) -> (state, metrics)``."""
    policy, critic = _nets(config, act_dim)
    opt_pi, opt_q = _optimizers(config)
    actor_every = 1 if config.variant == "reference" else config.policy_delay

    def update(state: TD3State, batch: Batch, key: jax.Array) -> tuple[TD3State, dict[str, jax.Array]]:
        k_critic, k_actor = jax.random.split(key)
        (q_loss, q_mean), q_grads = jax.value_and_grad(critic_loss, has_aux=True)(
            state.critic_params, state, batch, k_critic, critic=critic, policy=policy, config=config)
        q_updates, critic_opt = opt_q.update(q_grads, state.critic_opt, state.critic_params)
        critic_params = optax.apply_updates(state.critic_params, q_updates)
        step = state.step + 1

        def actor_step(_: None) -> tuple[dict, optax.OptState, jax.Array]:
            pi_loss, pi_grads = jax.value_and_grad(actor_loss)(state.policy_params, critic_params, batch.obs,
                                                               k_actor, critic=critic, policy=policy,
                                                               config=config)
            updates, opt = opt_pi.update(pi_grads, state.policy_opt, state.policy_params)
            return optax.apply_updates(state.policy_params, updates), opt, pi_loss

        def no_actor_step(_: None) -> tuple[dict, optax.OptState, jax.Array]:
            return state.policy_params, state.policy_opt, jnp.asarray(jnp.nan, jnp.float32)

        if actor_every == 1:
            policy_params, policy_opt, pi_loss = actor_step(None)
        else:
            policy_params, policy_opt, pi_loss = jax.lax.cond(step % actor_every == 0, actor_step,
                                                              no_actor_step, None)
        do_target = (step % config.target_update_interval) == 0

        def polyak(t: jax.Array, p: jax.Array) -> jax.Array:
            return jnp.where(do_target, (1.0 - config.tau) * t + config.tau * p, t)

        new_state = state.replace(
            policy_params=policy_params, critic_params=critic_params, policy_opt=policy_opt,
            critic_opt=critic_opt, step=step,
            target_policy_params=jax.tree.map(polyak, state.target_policy_params, policy_params),
            target_critic_params=jax.tree.map(polyak, state.target_critic_params, critic_params))
        return new_state, {"critic_loss": q_loss, "actor_loss": pi_loss, "q_mean": q_mean}

    return update


def make_explore(config: TD3Config, act_dim: int) -> Callable[[TD3State, jax.Array, jax.Array], jax.Array]:
    """Training-time action ``clip(tanh f(s) + N(0, σ_e²), -1, 1)``."""
    policy = MLP(config.hidden, act_dim, config.matmul_dtype)

    def explore(state: TD3State, obs: jax.Array, key: jax.Array) -> jax.Array:
        return noisy(jnp.tanh(policy.apply(state.policy_params, obs)), key, config.exploration_noise)

    return explore


def make_policy_apply(config: TD3Config, act_dim: int) -> tuple[Callable[[dict, jax.Array], jax.Array], MLP]:
    """The deterministic policy ``(policy_params, obs) -> tanh f(obs)`` and its network."""
    policy = MLP(config.hidden, act_dim, config.matmul_dtype)
    return (lambda params, obs: jnp.tanh(policy.apply(params, obs))), policy
