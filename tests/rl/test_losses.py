"""Pure parts of the learners on hand-built cases: log-probabilities, losses, targets, compile-once."""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from motorsynergy.errors import MotorsynergyError
from motorsynergy.rl import SACConfig, TD3Config, TrainConfig, Trainer
from motorsynergy.rl.common.buffer import Batch, ReplayBuffer
from motorsynergy.rl.common.envs import EnvShape, to_env_action
from motorsynergy.rl.sac import losses as sac_losses
from motorsynergy.rl.sac.networks import policy_network, sample_action
from motorsynergy.rl.sac.update import init_state as sac_init
from motorsynergy.rl.sac.update import make_update as sac_update
from motorsynergy.rl.td3.update import init_state as td3_init
from motorsynergy.rl.td3.update import make_update as td3_update


def test_sac_log_prob_matches_closed_form() -> None:
    """log pi(a|s) = sum log N(u; mu, sigma) - log(1 - tanh(u)^2 + eps), sigma = softplus(x) + 1e-5."""
    net = policy_network((8,), 2)
    params = net.init(jax.random.PRNGKey(0), jnp.zeros((1, 3)))
    obs = jnp.asarray([[0.3, -1.0, 2.0]])
    key = jax.random.PRNGKey(5)
    action, log_prob = sample_action(net, params, obs, key, 1e-5, 1e-6)
    out = np.asarray(net.apply(params, obs), np.float64)[0]
    mean, std = out[:2], np.log1p(np.exp(out[2:])) + 1e-5
    eps = np.asarray(jax.random.normal(key, (1, 2)), np.float64)[0]
    u = mean + std * eps
    expected = sum(-0.5 * ((u[i] - mean[i]) / std[i]) ** 2 - math.log(std[i] * math.sqrt(2 * math.pi))
                   - math.log(1 - math.tanh(u[i]) ** 2 + 1e-6) for i in range(2))
    np.testing.assert_allclose(np.asarray(action)[0], np.tanh(u), rtol=1e-5)
    np.testing.assert_allclose(float(log_prob[0]), expected, rtol=1e-4)


def test_alpha_loss_closed_form_and_gradient() -> None:
    log_prob = jnp.asarray([-1.0, -3.0])
    # L = -exp(log a) * mean(log pi + H) with H = -2: mean(-3, -5) = -4 -> L = 4 exp(log a); dL/dlog a = L
    value, grad = jax.value_and_grad(sac_losses.alpha_loss)(jnp.log(0.5), log_prob, -2.0)
    assert value == pytest.approx(2.0)
    assert grad == pytest.approx(2.0)


def test_polyak_and_target_interval_td3() -> None:
    cfg = TD3Config(hidden=(4,), target_update_interval=2, tau=0.25)
    state = td3_init(cfg, 3, 1, jax.random.PRNGKey(0))
    update = jax.jit(td3_update(cfg, 1))
    rng = np.random.default_rng(0)
    batch = Batch(rng.normal(size=(8, 3)).astype(np.float32), rng.uniform(-1, 1, (8, 1)).astype(np.float32),
                  rng.normal(size=8).astype(np.float32), rng.normal(size=(8, 3)).astype(np.float32),
                  np.zeros(8, np.float32))
    s1, _ = update(state, batch, jax.random.PRNGKey(1))  # step 1: no target update
    leaf = lambda t: np.asarray(jax.tree.leaves(t)[0])  # noqa: E731
    np.testing.assert_array_equal(leaf(s1.target_critic_params), leaf(state.target_critic_params))
    s2, _ = update(s1, batch, jax.random.PRNGKey(2))  # step 2: target <- 0.75 target + 0.25 online
    np.testing.assert_allclose(leaf(s2.target_critic_params),
                               0.75 * leaf(s1.target_critic_params) + 0.25 * leaf(s2.critic_params), rtol=1e-6)


@pytest.mark.parametrize(("variant", "moves"), [("standard", [False, True, False, True]),
                                                ("reference", [True, True, True, True])])
def test_td3_actor_delay_per_variant(variant: str, moves: list[bool]) -> None:
    cfg = TD3Config(hidden=(4,), variant=variant)
    state = td3_init(cfg, 3, 1, jax.random.PRNGKey(0))
    update = jax.jit(td3_update(cfg, 1))
    batch = _bandit_batch(8, 1, 0)
    for i, expected in enumerate(moves):
        new, metrics = update(state, batch, jax.random.PRNGKey(i))
        before, after = jax.tree.leaves(state.policy_params)[0], jax.tree.leaves(new.policy_params)[0]
        assert (not np.array_equal(before, after)) == expected
        assert np.isnan(float(metrics["actor_loss"])) == (not expected)
        state = new


def _bandit_batch(n: int, act_dim: int, seed: int) -> Batch:
    """One-step task: reward -|a - 0.5|^2 summed, every transition terminal (no bootstrap)."""
    rng = np.random.default_rng(seed)
    obs = rng.normal(size=(n, 3)).astype(np.float32)
    act = rng.uniform(-1, 1, (n, act_dim)).astype(np.float32)
    rew = -np.sum((act - 0.5) ** 2, axis=1).astype(np.float32)
    return Batch(obs, act, rew, obs, np.ones(n, np.float32))


@pytest.mark.parametrize("algo, matmul_dtype", [("sac", "float32"), ("td3", "float32"), ("sac", "bfloat16"),
                                               ("td3", "bfloat16")])
def test_losses_decrease_on_toy_task(algo: str, matmul_dtype: str) -> None:
    if algo == "sac":
        cfg = SACConfig(hidden=(32, 32), actor_lr=3e-3, critic_lr=3e-3, alpha_lr=3e-3, matmul_dtype=matmul_dtype)
        state, update = sac_init(cfg, 3, 2, jax.random.PRNGKey(0)), jax.jit(sac_update(cfg, 2))
    else:
        cfg = TD3Config(hidden=(32, 32), variant="standard", actor_lr=3e-4, critic_lr=3e-3,
                        matmul_dtype=matmul_dtype)
        state, update = td3_init(cfg, 3, 2, jax.random.PRNGKey(0)), jax.jit(td3_update(cfg, 2))
    batch = _bandit_batch(256, 2, 0)
    first = None
    for i in range(400):
        state, metrics = update(state, batch, jax.random.PRNGKey(i))
        first = float(metrics["critic_loss"]) if first is None else first
    assert float(metrics["critic_loss"]) < 0.1 * first
    # the learnt deterministic action approaches the optimum 0.5
    if algo == "sac":
        mean = np.asarray(policy_network(cfg.hidden, 2, matmul_dtype).apply(state.policy_params, batch.obs))[:, :2]
        action = np.tanh(mean)
    else:
        from motorsynergy.rl.common.networks import MLP

        action = np.tanh(np.asarray(MLP(cfg.hidden, 2, matmul_dtype).apply(state.policy_params, batch.obs)))
    assert np.abs(action.mean(axis=0) - 0.5).max() < 0.2


def test_action_scaling_and_buffer_ring() -> None:
    spec = EnvShape(obs_dim=1, act_dim=2, action_low=(-2.0, 0.0), action_high=(2.0, 1.0))
    np.testing.assert_allclose(to_env_action(np.array([-1.0, 1.0]), spec), [-2.0, 1.0])
    np.testing.assert_allclose(to_env_action(np.array([0.0, 0.0]), spec), [0.0, 0.5])
    buf = ReplayBuffer(1, 3, 1, 1)
    for i in range(5):
        buf.add(np.full((1, 1), i), np.zeros((1, 1)), np.full(1, i), np.zeros((1, 1)), np.zeros(1))
    assert buf.size == 3 and buf.pointer == 2
    np.testing.assert_array_equal(buf.reward[0], [3, 4, 2])  # FIFO: oldest (0, 1) overwritten


def test_configs_reject_bad_values() -> None:
    with pytest.raises(MotorsynergyError, match="batch_size"):
        TrainConfig(batch_size=0)
    with pytest.raises(MotorsynergyError, match="variant"):
        TD3Config(variant="fast")
    with pytest.raises(MotorsynergyError, match="unknown algorithm"):
        Trainer(TrainConfig(env_id="Pendulum-v1", algo="ppo"))
    with pytest.raises(MotorsynergyError, match="unknown environment"):
        Trainer(TrainConfig(env_id="Pendulumm-v1"))
    assert SACConfig().hidden == (256, 256) and SACConfig().actor_lr == 3e-4 and TD3Config().actor_lr == 1e-3


def test_update_is_compiled_once(tmp_path) -> None:
    cfg = TrainConfig(env_id="Pendulum-v1", algo_config=SACConfig(hidden=(8,)), seeds=(1, 2), epochs=2,
                      epoch_length=50, warmup_steps=20, batch_size=16, buffer_size=500, eval_episodes=1,
                      checkpoint_every=5, results=str(tmp_path))
    trainer = Trainer(cfg)
    trainer.run()
    assert trainer.step_fn._cache_size() == 1
    assert trainer.eval_fn._cache_size() == 1
