"""``updates_per_call = K``: K env steps with one policy, then K scanned updates in one call (a deviation).

Checked against an independent computation: the scanned call equals K separate jitted updates on the same
batches with the same key handling; the loop takes exactly one update per env step, records the deviation,
refuses a resume that changes K, and K = 1 stays the papers' loop (pinned in experiments/test_pinned_numbers.py).
"""

from __future__ import annotations

import json

import jax
import numpy as np
import pytest

from motorsynergy.errors import MotorsynergyError
from motorsynergy.rl import SACConfig, TD3Config, TrainConfig, Trainer
from motorsynergy.rl.common.buffer import Batch
from motorsynergy.rl.common.loop import learner_functions
from motorsynergy.rl.registry import get_algorithm
from motorsynergy.rundata import checkpoint_dir


def _config(tmp_path, **kw) -> TrainConfig:
    base = dict(env_id="Pendulum-v1", algo="sac", algo_config=SACConfig(hidden=(8, 8)), epochs=2,
                epoch_length=40, batch_size=16, buffer_size=2000, warmup_steps=50, eval_episodes=1,
                checkpoint_every=1, results=str(tmp_path))
    base.update(kw)
    return TrainConfig(**base)


@pytest.mark.parametrize("algo, config", [("sac", SACConfig(hidden=(8, 8))), ("td3", TD3Config(hidden=(8, 8)))])
def test_scanned_updates_equal_separate_updates(algo, config) -> None:
    algorithm = get_algorithm(algo)
    obs_dim, act_dim, k_updates, batch = 3, 1, 5, 16
    state = algorithm.init_state(config, obs_dim, act_dim, jax.random.PRNGKey(3))
    fns = learner_functions(algorithm, config, obs_dim, act_dim)
    rng = np.random.default_rng(0)
    batches = Batch(rng.normal(size=(k_updates, batch, obs_dim)).astype(np.float32),
                    rng.uniform(-1, 1, (k_updates, batch, act_dim)).astype(np.float32),
                    rng.normal(size=(k_updates, batch)).astype(np.float32),
                    rng.normal(size=(k_updates, batch, obs_dim)).astype(np.float32),
                    (rng.uniform(size=(k_updates, batch)) < 0.1).astype(np.float32))
    packed = np.concatenate([batches.obs, batches.action, batches.reward[..., None], batches.next_obs,
                             batches.terminal[..., None]], axis=-1)  # the buffer's row layout
    obs = np.ones(obs_dim, np.float32)
    scanned, metric_rows, action = jax.jit(fns["step_many_one"])(state, packed, obs)

    update = jax.jit(fns["update"])
    by_hand = state
    losses = []
    for i in range(k_updates):  # the same key handling as the scan, one update per call
        key, k_update = jax.random.split(by_hand.key)
        by_hand, m = update(by_hand.replace(key=key), jax.tree.map(lambda x, i=i: x[i], batches), k_update)
        losses.append(m)
    key, k_act = jax.random.split(by_hand.key)
    by_hand = by_hand.replace(key=key)
    explore = algorithm.make_explore(config, act_dim)
    expected_action = explore(by_hand, obs[None], k_act)[0]

    for a, b in zip(jax.tree.leaves(scanned), jax.tree.leaves(by_hand), strict=True):
        np.testing.assert_allclose(np.asarray(a), np.asarray(b), rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(np.asarray(action), np.asarray(expected_action), rtol=1e-5, atol=1e-6)
    assert metric_rows.shape == (k_updates, len(losses[0]))
    for i, name in enumerate(sorted(losses[0])):  # the metric vector's columns, in sorted name order
        by_hand_metric = [float(m[name]) for m in losses]
        np.testing.assert_allclose(np.asarray(metric_rows[:, i]), by_hand_metric, rtol=1e-5, atol=1e-6)
    assert not np.allclose(np.asarray(jax.tree.leaves(scanned)[0]), np.asarray(jax.tree.leaves(state)[0]))


@pytest.mark.parametrize("batching", ["loop", "vmap"])
def test_loop_with_k_updates_takes_one_update_per_env_step_and_records_it(tmp_path, batching) -> None:
    # K = 3 does not divide the epoch length 40: the last call of each epoch takes the 1 step left
    trainer = Trainer(_config(tmp_path, updates_per_call=3, seeds=(1, 2), seed_batching=batching))
    trainer.run()
    assert trainer.train_steps == 80 and trainer.env_steps == 50 + 80
    rows = (trainer.runs[0] / "progress.csv").read_text().splitlines()
    header = rows[0].split(",")
    last = dict(zip(header, rows[-1].split(","), strict=True))
    assert int(last["train_steps"]) == 80 and np.isfinite(float(last["train/critic_loss"]))
    record = json.loads((trainer.runs[0] / "run.json").read_text())
    assert record["deviations"] == {"updates_per_call": 3} and record["config"]["updates_per_call"] == 3
    meta = json.loads((checkpoint_dir(trainer.runs[0], 2) / "meta.json").read_text())
    assert meta["train"]["updates_per_call"] == 3
    # the two seeds learned differently, and K = 3 differs from K = 1 on the same seed
    other = Trainer(_config(tmp_path / "k1", seeds=(1,)))
    other.run()
    a = jax.tree.leaves(trainer.states()[0])
    b = jax.tree.leaves(other.states()[0])
    assert not all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))
    assert json.loads((other.runs[0] / "run.json").read_text())["deviations"] == {}


def test_resume_with_another_k_is_refused_and_the_same_k_is_exact(tmp_path) -> None:
    Trainer(_config(tmp_path / "a", updates_per_call=4, epochs=1, save_buffer=True)).run()
    with pytest.raises(MotorsynergyError, match="updates_per_call"):
        Trainer(_config(tmp_path / "a", updates_per_call=2, resume=True, save_buffer=True)).run()
    resumed = Trainer(_config(tmp_path / "a", updates_per_call=4, resume=True, save_buffer=True))
    resumed.run()
    straight = Trainer(_config(tmp_path / "b", updates_per_call=4, save_buffer=True))
    straight.run()
    for x, y in zip(jax.tree.leaves(resumed.states()[0]), jax.tree.leaves(straight.states()[0]), strict=True):
        np.testing.assert_array_equal(x, y)


def test_a_checkpoint_without_the_key_resumes_as_k_1(tmp_path) -> None:
    Trainer(_config(tmp_path, epochs=1)).run()
    meta = json.loads((checkpoint_dir(Trainer(_config(tmp_path)).runs[0], 1) / "meta.json").read_text())
    assert "updates_per_call" not in meta["train"]  # K = 1 is not written: older checkpoints read the same
    Trainer(_config(tmp_path, resume=True)).run()
    with pytest.raises(MotorsynergyError, match=r"train.updates_per_call: 1 -> 2"):
        Trainer(_config(tmp_path, epochs=3, resume=True, updates_per_call=2)).run()


def test_updates_per_call_must_be_positive() -> None:
    with pytest.raises(MotorsynergyError, match="updates_per_call"):
        TrainConfig(updates_per_call=0)
