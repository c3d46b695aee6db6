"""``learner_state = "flat"``: the learner state held as one buffer per dtype (rl/common/flatstate.py).

Packing is exact (a state round-trips bit for bit, checkpoints store the same leaves, resume is exact); the
training it gives agrees with the leaf-per-buffer call to float tolerance (XLA rounds one fusion differently);
run.json says per command which layout trained.
"""

from __future__ import annotations

import json

import jax
import numpy as np
import pytest

from learner_helpers import checkpoint_learner, same_learner
from motorsynergy.errors import MotorsynergyError
from motorsynergy.rl import SACConfig, TD3Config, TrainConfig, Trainer, train
from motorsynergy.rl.common.flatstate import FlatLayout
from motorsynergy.rl.registry import get_algorithm
from motorsynergy.rundata import run_dir

BASE = dict(env_id="Pendulum-v1", algo_config=SACConfig(hidden=(16, 16)), epoch_length=100, warmup_steps=64,
            batch_size=32, buffer_size=1000, eval_episodes=1, checkpoint_every=1)


@pytest.mark.parametrize("algo, config", [("sac", SACConfig(hidden=(8, 8))), ("td3", TD3Config(hidden=(8, 8)))])
def test_a_state_round_trips_bit_for_bit_on_the_host_and_in_a_jit(algo, config) -> None:
    algorithm = get_algorithm(algo)
    state = algorithm.init_state(config, 3, 1, jax.random.PRNGKey(3))
    layout = FlatLayout(state)
    flats = layout.pack_host(state)
    assert len(flats) == len(layout.dtypes) == len({np.dtype(x.dtype) for x in jax.tree.leaves(state)})
    assert sum(f.size for f in flats) == sum(x.size for x in jax.tree.leaves(state))
    for back in (layout.unpack_host(flats), jax.device_get(jax.jit(layout.unpack)(jax.jit(layout.pack)(state)))):
        assert jax.tree.structure(back) == jax.tree.structure(state)
        for a, b in zip(jax.tree.leaves(back), jax.tree.leaves(state), strict=True):
            assert a.dtype == b.dtype and a.shape == b.shape and np.array_equal(a, np.asarray(b))
    # the jitted pack is the host pack, element for element
    for a, b in zip(jax.jit(layout.pack)(state), flats, strict=True):
        assert np.array_equal(np.asarray(a), b)
    with pytest.raises(ValueError, match="layout has"):
        layout.unpack_host(tuple(f[:-1] for f in flats))


def test_flat_training_agrees_with_the_leaves_to_float_tolerance_and_records_its_layout(tmp_path) -> None:
    leaves = Trainer(TrainConfig(**BASE, epochs=2, seeds=(1,), results=str(tmp_path / "leaves")))
    leaves.run()
    flat = Trainer(TrainConfig(**BASE, epochs=2, seeds=(1,), learner_state="flat", results=str(tmp_path / "flat")))
    flat.run()
    assert flat.seed_batch.layout is not None and leaves.seed_batch.layout is None
    assert isinstance(flat.seed_batch.state[0], tuple)  # three buffers, not the 74-leaf tree
    a, b = checkpoint_learner(tmp_path / "leaves", 1, 2), checkpoint_learner(tmp_path / "flat", 1, 2)
    assert a.keys() == b.keys()
    for k in a:  # the same checkpoint format, the same numbers up to XLA's rounding
        np.testing.assert_allclose(b[k], a[k], rtol=1e-3, atol=1e-4, err_msg=k)
    # the evaluation acts from the flat state as from the leaves
    obs = np.random.default_rng(0).normal(size=(1, 5, 3)).astype(np.float32)
    flat.seed_batch.set_states(leaves.states())
    np.testing.assert_array_equal(flat.seed_batch.eval_actions(obs), leaves.seed_batch.eval_actions(obs))
    meta = json.loads((run_dir(tmp_path / "flat", "default", "Pendulum-v1", "sac", 1) / "run.json").read_text())
    assert meta["config"]["learner_state"] == "flat" and meta["history"][-1]["learner_state"] == "flat"


def test_flat_resume_is_exact_and_a_resume_may_switch_the_layout(tmp_path) -> None:
    exact = dict(save_buffer=True, seeds=(2,))
    train(TrainConfig(**BASE, **exact, epochs=3, learner_state="flat", results=str(tmp_path / "full")))
    train(TrainConfig(**BASE, **exact, epochs=2, learner_state="flat", results=str(tmp_path / "resumed")))
    resumed = str(tmp_path / "resumed")
    train(TrainConfig(**BASE, **exact, epochs=3, learner_state="flat", resume=True, results=resumed))
    a, b = checkpoint_learner(tmp_path / "full", 2, 3), checkpoint_learner(tmp_path / "resumed", 2, 3)
    assert same_learner(a, b)
    train(TrainConfig(**BASE, **exact, epochs=4, resume=True, results=str(tmp_path / "resumed")))  # leaves now
    meta = json.loads((run_dir(tmp_path / "resumed", "default", "Pendulum-v1", "sac", 2) / "run.json").read_text())
    assert [(h["event"], h["learner_state"]) for h in meta["history"]] == [
        ("start", "flat"), ("resume", "flat"), ("resume", "leaves")]


def test_vmapped_flat_seeds_agree_with_vmapped_leaves(tmp_path) -> None:
    base = {**BASE, "epochs": 1, "seeds": (4, 5), "seed_batching": "vmap"}
    leaves = Trainer(TrainConfig(**base, results=str(tmp_path / "leaves")))
    leaves.run()
    flat = Trainer(TrainConfig(**base, learner_state="flat", results=str(tmp_path / "flat")))
    flat.run()  # its evaluation episodes act from the stacked flat buffers
    assert flat.vmapped and flat.step_fn._cache_size() == 1
    obs = np.random.default_rng(1).normal(size=(2, 4, 3)).astype(np.float32)
    flat.seed_batch.set_states(leaves.states())
    np.testing.assert_array_equal(flat.seed_batch.eval_actions(obs), leaves.seed_batch.eval_actions(obs))
    for seed in (4, 5):
        a, b = checkpoint_learner(tmp_path / "leaves", seed, 1), checkpoint_learner(tmp_path / "flat", seed, 1)
        for k in a:
            np.testing.assert_allclose(b[k], a[k], rtol=1e-3, atol=1e-4, err_msg=f"seed {seed} {k}")


def test_a_state_that_cannot_be_flattened_is_refused_clearly() -> None:
    state = {"params": np.zeros(3, np.float32), "key": jax.random.key(0)}  # a typed key has no numpy dtype
    with pytest.raises(MotorsynergyError, match=r"plain numeric array.*\['key'\].*--learner-state leaves"):
        FlatLayout(state)


def test_an_unknown_layout_is_refused() -> None:
    with pytest.raises(MotorsynergyError, match=r"learner_state must be one of .leaves., .flat."):
        TrainConfig(learner_state="packed")  # type: ignore[arg-type]


def test_flat_k_updates_per_call_agree_with_the_leaves(tmp_path) -> None:
    """The scanned K-update call (``updates_per_call``) takes and returns the flat buffers too."""
    base = {**BASE, "eval_episodes": 0, "epochs": 1, "seeds": (3,), "updates_per_call": 4}
    train(TrainConfig(**base, results=str(tmp_path / "leaves")))
    flat = Trainer(TrainConfig(**base, learner_state="flat", results=str(tmp_path / "flat")))
    flat.run()
    assert isinstance(flat.seed_batch.state[0], tuple)
    a, b = checkpoint_learner(tmp_path / "leaves", 3, 1), checkpoint_learner(tmp_path / "flat", 3, 1)
    for k in a:
        np.testing.assert_allclose(b[k], a[k], rtol=1e-3, atol=1e-4, err_msg=k)
