"""The learning call takes the batch as one packed array and returns its metrics as one vector: checked against
the algorithm's own update on the five batch arrays, with the same key handling, step after step.

At the quick scale's learner shape (64x64, batch 128) the two agree bit for bit; at 8x8 with batch 32 XLA fuses
the split into its small matrix products and they agree to float tolerance (docs/benchmarks.md, section 12).
"""

from __future__ import annotations

import jax
import numpy as np
import pytest

from motorsynergy.rl import SACConfig, TD3Config
from motorsynergy.rl.common.buffer import Batch, unpack_batch
from motorsynergy.rl.common.loop import learner_functions
from motorsynergy.rl.registry import get_algorithm

OBS_DIM, ACT_DIM = 17, 6  # HalfCheetah's


def _run_both(algo: str, config, batch: int, steps: int):
    algorithm = get_algorithm(algo)
    state0 = algorithm.init_state(config, OBS_DIM, ACT_DIM, jax.random.PRNGKey(7))
    fns = learner_functions(algorithm, config, OBS_DIM, ACT_DIM)
    update, explore = jax.jit(fns["update"]), algorithm.make_explore(config, ACT_DIM)
    rng = np.random.default_rng(0)
    width = 2 * OBS_DIM + ACT_DIM + 2
    rows = [rng.normal(size=(batch, width)).astype(np.float32) for _ in range(steps)]
    for r in rows:
        r[:, OBS_DIM:OBS_DIM + ACT_DIM] = np.tanh(r[:, OBS_DIM:OBS_DIM + ACT_DIM])  # actions in [-1, 1]
        r[:, -1] = (r[:, -1] > 1.5).astype(np.float32)  # terminal flags
    obs = rng.normal(size=(steps, OBS_DIM)).astype(np.float32)

    packed_step = jax.jit(fns["step_one"])
    state, packed_out = state0, []
    for t in range(steps):
        state, metrics, action = packed_step(state, rows[t], obs[t])
        packed_out.append((np.asarray(metrics), np.asarray(action)))
    packed_state = state

    @jax.jit
    def act(state, obs, key):
        return explore(state, obs[None], key)[0]

    state, by_hand = state0, []
    for t in range(steps):  # the five arrays, as separate contiguous inputs of the update
        five = Batch(*(np.ascontiguousarray(x) for x in unpack_batch(rows[t], OBS_DIM, ACT_DIM)))
        key, k_update, k_act = jax.random.split(state.key, 3)
        state, metrics = update(state.replace(key=key), five, k_update)
        vector = np.array([float(metrics[name]) for name in sorted(metrics)], np.float32)
        by_hand.append((vector, np.asarray(act(state, obs[t], k_act))))
    return packed_state, packed_out, state, by_hand


@pytest.mark.parametrize("algo, config",
                         [("sac", SACConfig(hidden=(64, 64))), ("td3", TD3Config(hidden=(64, 64)))])
def test_the_packed_call_gives_the_updates_numbers_bit_for_bit_at_64x64(algo, config) -> None:
    packed_state, packed_out, state, by_hand = _run_both(algo, config, batch=128, steps=8)
    for a, b in zip(jax.tree.leaves(packed_state), jax.tree.leaves(state), strict=True):
        np.testing.assert_array_equal(np.asarray(a), np.asarray(b))
    for (m1, a1), (m2, a2) in zip(packed_out, by_hand, strict=True):
        np.testing.assert_array_equal(m1, m2)
        np.testing.assert_array_equal(a1, a2)
    assert not np.array_equal(np.asarray(jax.tree.leaves(packed_state)[0]),
                              np.asarray(jax.tree.leaves(get_algorithm(algo).init_state(
                                  config, OBS_DIM, ACT_DIM, jax.random.PRNGKey(7)))[0]))  # it did learn


def test_the_packed_call_agrees_to_float_tolerance_at_8x8() -> None:
    packed_state, packed_out, state, by_hand = _run_both("sac", SACConfig(hidden=(8, 8)), batch=32, steps=3)
    for a, b in zip(jax.tree.leaves(packed_state), jax.tree.leaves(state), strict=True):
        np.testing.assert_allclose(np.asarray(a), np.asarray(b), rtol=1e-5, atol=1e-6)
    for (m1, a1), (m2, a2) in zip(packed_out, by_hand, strict=True):
        np.testing.assert_allclose(m1, m2, rtol=1e-5, atol=1e-6)
        np.testing.assert_allclose(a1, a2, rtol=1e-5, atol=1e-6)
