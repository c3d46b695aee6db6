"""The opt-in bfloat16 hidden matmuls: exact against hand-rounded products, same parameters, still learns."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from motorsynergy.errors import MotorsynergyError
from motorsynergy.rl import SACConfig, TD3Config, TrainConfig, list_checkpoints, load_policy, train
from motorsynergy.rl.common.networks import MLP, TwinQ, _transposed_copy, bf16_matmul


def _bf(a: np.ndarray) -> np.ndarray:
    """Round to the nearest bfloat16, back in float64 (the rounding the products must use)."""
    return np.asarray(jnp.asarray(np.asarray(a, np.float32), jnp.bfloat16), np.float64)


def test_bf16_matmul_forward_and_gradients_match_rounded_products() -> None:
    rng = np.random.default_rng(0)
    x, w, c = rng.normal(size=(6, 16)), rng.normal(size=(16, 4)), rng.normal(size=(6, 4))
    xj, wj, cj = (jnp.asarray(a, jnp.float32) for a in (x, w, c))
    y = np.asarray(bf16_matmul(xj, wj), np.float64)
    np.testing.assert_allclose(y, _bf(x) @ _bf(w), rtol=1e-6, atol=1e-6)  # float32 accumulation of exact products
    # L = sum(c * y): dL/dx = bf(c) bf(w)^T, dL/dw = bf(x)^T bf(c)
    dx, dw = jax.grad(lambda a, b: jnp.sum(cj * bf16_matmul(a, b)), argnums=(0, 1))(xj, wj)
    np.testing.assert_allclose(np.asarray(dx), _bf(c) @ _bf(w).T, rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(np.asarray(dw), _bf(x).T @ _bf(c), rtol=1e-6, atol=1e-6)
    # and within bfloat16 rounding (at most 2^-8 relative per input) of the exact product
    assert np.all(np.abs(y - x @ w) <= 2.0**-7 * (np.abs(x) @ np.abs(w)))


def test_bf16_matmul_handles_leading_axes_and_vmap() -> None:
    rng = np.random.default_rng(1)
    x = jnp.asarray(rng.normal(size=(3, 5, 8)), jnp.float32)
    w = jnp.asarray(rng.normal(size=(3, 8, 2)), jnp.float32)
    per_seed = jax.vmap(bf16_matmul)(x, w)  # one kernel per seed, as vmapped seeds use it
    for i in range(3):
        np.testing.assert_array_equal(np.asarray(per_seed[i]), np.asarray(bf16_matmul(x[i], w[i])))
    grads = jax.vmap(jax.grad(lambda a, b: jnp.sum(bf16_matmul(a, b) ** 2), argnums=1))(x, w)
    for i in range(3):
        expect = jax.grad(lambda b, a=x[i]: jnp.sum(bf16_matmul(a, b) ** 2))(w[i])
        np.testing.assert_allclose(np.asarray(grads[i]), np.asarray(expect), rtol=1e-6)


@pytest.mark.parametrize("shape", [(256, 7), (12, 5), (7, 3), (1, 4)])
def test_transposed_copy_is_the_transpose(shape: tuple[int, int]) -> None:
    a = jnp.arange(np.prod(shape), dtype=jnp.float32).reshape(shape)
    np.testing.assert_array_equal(np.asarray(jax.jit(_transposed_copy)(a)), np.asarray(a).T)


def _bf16_dots(fn, *args) -> int:
    """How many dot products with bfloat16 operands the compiled ``fn`` performs."""
    text = jax.jit(fn).lower(*args).as_text()
    return sum(1 for line in text.splitlines() if "dot_general" in line and "xbf16>" in line.split("->")[0])


def test_only_hidden_to_hidden_layers_use_bf16_forward_and_backward() -> None:
    obs = jnp.ones((4, 3))
    for hidden, expected in (((32,), 0), ((32, 32), 1), ((32, 32, 32), 2)):
        net = MLP(hidden, 2, "bfloat16")
        params = net.init(jax.random.PRNGKey(0), obs)
        assert _bf16_dots(net.apply, params, obs) == expected
        loss = lambda p, net=net: jnp.sum(net.apply(p, obs) ** 2)  # noqa: E731
        assert _bf16_dots(jax.grad(loss), params) == 3 * expected  # forward + two backward products each
        assert _bf16_dots(MLP(hidden, 2).apply, params, obs) == 0


def test_parameters_are_the_same_tree_and_outputs_agree_closely() -> None:
    obs, act = jax.random.normal(jax.random.PRNGKey(1), (64, 5)), jax.random.normal(jax.random.PRNGKey(2), (64, 2))
    q32, q16 = TwinQ((64, 64)), TwinQ((64, 64), "bfloat16")
    params = q32.init(jax.random.PRNGKey(0), obs, act)
    params16 = q16.init(jax.random.PRNGKey(0), obs, act)
    assert jax.tree.structure(params) == jax.tree.structure(params16)
    for a, b in zip(jax.tree.leaves(params), jax.tree.leaves(params16), strict=True):
        assert a.dtype == b.dtype == jnp.float32 and np.array_equal(a, b)  # same init, float32 storage
    for v32, v16 in zip(q32.apply(params, obs, act), q16.apply(params, obs, act), strict=True):
        np.testing.assert_allclose(np.asarray(v16), np.asarray(v32), atol=0.02 * float(jnp.abs(v32).max()))


def test_configs_reject_unknown_matmul_dtype() -> None:
    for config in (SACConfig, TD3Config):
        with pytest.raises(MotorsynergyError, match="matmul_dtype") as info:
            config(matmul_dtype="float16")
        assert "bfloat16" in str(info.value)


def test_bf16_run_checkpoints_and_loads_with_bf16_policy(tmp_path) -> None:
    algo_config = SACConfig(hidden=(16, 16), matmul_dtype="bfloat16")
    cfg = TrainConfig(env_id="Pendulum-v1", algo_config=algo_config, epochs=1, epoch_length=200, warmup_steps=100,
                      batch_size=32, buffer_size=1000, eval_episodes=1, checkpoint_every=1, results=str(tmp_path))
    run = train(cfg)[0]
    policy = load_policy(list_checkpoints(run)[-1][1])
    obs = np.random.default_rng(0).normal(size=(5, 3)).astype(np.float32)
    mean16 = MLP((16, 16), 2, "bfloat16").apply(policy.params, obs)[:, :1]
    np.testing.assert_array_equal(np.asarray(policy.act(obs)), np.asarray(jnp.tanh(mean16)))
