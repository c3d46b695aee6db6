"""The learner loop's parts: seed batching behind one interface, host state saved and restored as one, evaluation
over declared info terms."""

from __future__ import annotations

import json

import gymnasium
import jax
import jax.numpy as jnp
import numpy as np
import pytest

from motorsynergy.rl.common.envs import EnvShape
from motorsynergy.rl.common.evaluate import evaluate
from motorsynergy.rl.common.hoststate import HOST_RNG_STREAM, HostState
from motorsynergy.rl.common.seeds import LoopedSeeds, VmappedSeeds


def _toy_functions():
    """A 'learner' whose state is (w, key): update w += mean(reward) of a packed batch (reward in column 0),
    metrics [w, 2w], act = w * obs + noise; it evaluates from w alone (``policy_of``)."""

    def step_one(state, packed, obs):
        w, key = state
        key, k = jax.random.split(key)
        w = w + jnp.mean(packed[:, 0])
        return (w, key), jnp.stack([w, 2 * w]), w * obs + jax.random.normal(k, obs.shape)

    def act_one(state, obs):
        w, key = state
        key, k = jax.random.split(key)
        return (w, key), w * obs + jax.random.normal(k, obs.shape)

    def eval_one(w, obs):
        return w * obs

    return step_one, act_one, eval_one


def test_vmapped_and_looped_seeds_step_alike() -> None:
    n = 3
    states = [(jnp.float32(k), jax.random.PRNGKey(k)) for k in range(n)]
    batches = [np.full((n, 4, 3), float(t + 1), np.float32) for t in range(3)]  # (n_seeds, batch, width)
    obs = np.arange(n * 2, dtype=np.float32).reshape(n, 2)
    out = {}
    for cls in (VmappedSeeds, LoopedSeeds):
        seeds = cls(n, *_toy_functions(), policy_of=lambda state: state[0])
        seeds.set_states(states)
        actions = [seeds.act(obs)]
        per_step = []
        for batch in batches:
            metrics, action = seeds.learn(batch, obs)
            per_step.append(metrics)
            actions.append(action)
        stacked = seeds.stack_metrics(per_step, ["w", "w2"])
        out[cls] = (np.stack(actions), stacked["w"], stacked["w2"], seeds.eval_actions(obs[:, None]),
                    [float(s[0]) for s in seeds.states()])  # fmt: skip
    (a1, m1, d1, e1, s1), (a2, m2, d2, e2, s2) = out.values()
    np.testing.assert_allclose(a1, a2, rtol=1e-6)
    assert m1.shape == (3, n) and np.array_equal(m1, m2) and s1 == s2 == [k + 6.0 for k in range(n)]
    np.testing.assert_array_equal(m1[:, 0], [1.0, 3.0, 6.0])  # w after each step, seed 0 (w starts at 0)
    np.testing.assert_array_equal(d1, 2 * m1)  # metric columns keep their names
    np.testing.assert_array_equal(d1, d2)
    np.testing.assert_array_equal(e1, e2)
    np.testing.assert_allclose(e1[:, 0], np.array(s1)[:, None] * obs)  # evaluation from w alone
    with pytest.raises(ValueError, match="2 metric columns but 1 names"):
        seeds.stack_metrics(per_step, ["w"])


def test_host_state_saves_and_restores_as_one() -> None:
    host = HostState.fresh((4, 5))
    host.epoch, host.env_steps, host.train_steps, host.wall_time_s = 3, 3600, 3000, 12.5
    host.episodes[:] = (4, 6)
    for rng in host.rngs:
        rng.uniform(size=7)  # advance the generators
    metas = [json.loads(json.dumps(host.to_meta(k))) for k in range(2)]  # as written to meta.json
    back = HostState.fresh((4, 5))
    back.restore(3, metas)
    assert (back.epoch, back.env_steps, back.train_steps, back.wall_time_s) == (3, 3600, 3000, 12.5)
    assert back.episodes.tolist() == [4, 6]
    for a, b in zip(back.rngs, host.rngs, strict=True):
        assert a.uniform() == b.uniform()
    assert HostState.fresh((4,)).rngs[0].uniform() == np.random.default_rng([4, HOST_RNG_STREAM]).uniform()


class _Env(gymnasium.Env):
    """One-dimensional env: obs = step count, reward 1, info term 'cost' = 2 per step, 5 steps."""

    observation_space = gymnasium.spaces.Box(-np.inf, np.inf, (1,))
    action_space = gymnasium.spaces.Box(-1.0, 1.0, (1,))

    def reset(self, *, seed=None, options=None):
        self.t = 0
        return np.zeros(1), {}

    def step(self, action):
        self.t += 1
        return np.full(1, float(self.t)), 1.0, False, self.t == 5, {"cost": 2.0}


def test_evaluation_sums_the_declared_info_terms() -> None:
    envs = [[_Env(), _Env()]]
    shape = EnvShape(obs_dim=1, act_dim=1, action_low=(-1.0,), action_high=(1.0,))
    rows = evaluate(envs, lambda obs: np.zeros((*obs.shape[:2], 1)), (1,), 0, 100, shape,
                    terms=(("eval/cost_mean", "cost"), ("eval/missing_mean", "not_reported")))  # fmt: skip
    row = rows[0]
    assert list(row) == ["eval/return_mean", "eval/return_std", "eval/cost_mean", "eval/missing_mean",
                         "eval/length_mean"]  # fmt: skip
    assert (row["eval/return_mean"], row["eval/cost_mean"], row["eval/length_mean"]) == (5.0, 10.0, 5.0)
    assert np.isnan(row["eval/missing_mean"])
    assert evaluate([[]], lambda obs: obs, (1,), 0, 10, shape) == [{}]


@pytest.mark.parametrize("epoch", [0, 2])
def test_evaluation_resets_are_seeded_per_epoch(epoch) -> None:
    seen = []

    class Seeded(_Env):
        def reset(self, *, seed=None, options=None):
            seen.append(seed)
            return super().reset(seed=seed)

    shape = EnvShape(obs_dim=1, act_dim=1, action_low=(-1.0,), action_high=(1.0,))
    evaluate([[Seeded(), Seeded()]], lambda obs: np.zeros((*obs.shape[:2], 1)), (7,), epoch, 10, shape)
    from motorsynergy.rl.common.envs import reset_seed

    assert seen == [reset_seed(7, 1, epoch * 2 + i) for i in range(2)]


def test_run_json_records_the_target_speed_that_turns_the_evaluation_sum_into_p():
    """The evaluation sums ori_reward; the papers' P adds L v* (docs/synergy.md), so v* goes into run.json."""
    import motorsynergy.tasks as tasks
    from motorsynergy.rl.common.envs import env_metadata

    assert env_metadata(tasks.make("FullCheetahHeavy-SymlossG-v4")) == {"analysis_agent": "FCheavy",
                                                                         "target_speed": 3.0}
    assert env_metadata(tasks.make("HalfCheetah-Energy0-v0"))["target_speed"] is None
