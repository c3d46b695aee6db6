"""Checkpoints: round trip, listing, corrupt/truncated files, refusal to overwrite, NaN stop."""

from __future__ import annotations

import json

import gymnasium
import jax
import numpy as np
import pytest

from motorsynergy.errors import MotorsynergyError
from motorsynergy.rl import SACConfig, TD3Config, TrainConfig, Trainer, list_checkpoints, load_policy, train
from motorsynergy.rl.common.checkpoint import flatten_tree
from motorsynergy.rundata import RUN_JSON


def _config(tmp_path, **kw) -> TrainConfig:
    base = dict(env_id="Pendulum-v1", algo_config=SACConfig(hidden=(8,)), seeds=(3,), epochs=2, epoch_length=40,
                warmup_steps=20, batch_size=16, buffer_size=500, eval_episodes=1, checkpoint_every=1,
                save_buffer=True, results=str(tmp_path))
    base.update(kw)
    return TrainConfig(**base)


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("ckpt")
    trainer = Trainer(_config(tmp))
    trainer.run()
    return trainer


def test_round_trip_policy_and_learner(trained, tmp_path) -> None:
    run = trained.runs[0]
    assert [e for e, _ in list_checkpoints(run)] == [1, 2]
    policy = load_policy(list_checkpoints(run)[-1][1])
    assert (policy.env_id, policy.algo, policy.epoch, policy.act_dim) == ("Pendulum-v1", "sac", 2, 1)
    obs = np.random.default_rng(0).normal(size=(5, 3)).astype(np.float32)
    state = trained.states()[0]
    np.testing.assert_array_equal(np.asarray(policy.act(obs)),
                                  np.asarray(trained.eval_fn(trained.seed_batch.policy_of(state), obs)))
    np.testing.assert_allclose(policy.env_action(np.array([[1.0]])), [[2.0]])  # Pendulum bounds are [-2, 2]
    # a resumed trainer restores the learner state exactly
    other = Trainer(_config(run.parents[3], resume=True))
    assert other.restore() and other.epoch == 2
    a, b = flatten_tree(other.states()[0]), flatten_tree(state)
    assert a.keys() == b.keys() and all(np.array_equal(a[k], b[k]) for k in a)
    assert other.buffer.size == trained.buffer.size
    size = other.buffer.size
    np.testing.assert_array_equal(other.buffer.obs[:, :size], trained.buffer.obs[:, :size])
    meta = json.loads((run / "run.json").read_text())
    assert set(RUN_JSON) <= meta.keys() and meta["status"] == "complete" and meta["analysis_agent"] is None
    header = (run / "progress.csv").read_text().splitlines()[0].split(",")
    for column in ("env_steps", "train/sps", "train/return", "eval/return_mean", "eval/ori_return_mean",
                   "eval/energy_mean", "train/critic_loss", "train/alpha", "train/entropy"):
        assert column in header


def test_list_checkpoints_skips_incomplete(trained) -> None:
    root = trained.runs[0] / "checkpoints"
    (root / ".000003.abc.tmp").mkdir()
    (root / "000004").mkdir()  # no meta.json: an incomplete folder
    assert [e for e, _ in list_checkpoints(trained.runs[0])] == [1, 2]
    Trainer(_config(root.parents[4], resume=True)).restore()  # resume clears the killed write's leftovers
    assert not (root / ".000003.abc.tmp").exists()


def test_checkpoints_of_one_shape_share_one_policy_program(trained, tmp_path) -> None:
    """A run's checkpoints reuse one jitted policy (no trace or compile per checkpoint), and the actions are
    those of a program built afresh; another learner shape gets its own program."""
    from motorsynergy.rl import policy as policy_module

    (_, first), (_, second) = list_checkpoints(trained.runs[0])
    a, b = load_policy(first), load_policy(second)
    assert a._apply is b._apply
    obs = np.random.default_rng(1).normal(size=(4, 3)).astype(np.float32)
    cached = np.asarray(b.act(obs))
    policy_module._cached_policy_program.cache_clear()
    fresh = load_policy(second)
    assert fresh._apply is not b._apply
    np.testing.assert_array_equal(np.asarray(fresh.act(obs)), cached)
    other = Trainer(_config(tmp_path, algo_config=SACConfig(hidden=(4,)), epochs=1))
    other.run()
    smaller = load_policy(list_checkpoints(other.runs[0])[-1][1])
    assert smaller._apply is not fresh._apply and np.asarray(smaller.act(obs)).shape == (4, 1)


def _copy_checkpoint(trained, tmp_path):
    import shutil

    src = list_checkpoints(trained.runs[0])[-1][1]
    dst = tmp_path / "ck"
    shutil.copytree(src, dst)
    return dst


def test_corrupt_and_truncated_files_give_clear_errors(trained, tmp_path) -> None:
    ck = _copy_checkpoint(trained, tmp_path)
    data = bytearray((ck / "policy.npz").read_bytes())
    data[len(data) // 2] ^= 0xFF
    (ck / "policy.npz").write_bytes(bytes(data))
    with pytest.raises(MotorsynergyError, match="truncated or corrupt"):
        load_policy(ck)
    (ck / "policy.npz").write_bytes(bytes(data[: len(data) // 3]))
    with pytest.raises(MotorsynergyError, match="truncated or corrupt"):
        load_policy(ck)
    (ck / "meta.json").write_text('{"format": "motorsynergy-rl-checkpoint/1", "algo": "sa')
    with pytest.raises(MotorsynergyError, match="not valid JSON"):
        load_policy(ck)
    with pytest.raises(MotorsynergyError, match="not found"):
        load_policy(tmp_path / "nowhere")


def test_resume_with_corrupt_checkpoint_never_half_loads(trained, tmp_path) -> None:
    import shutil

    results = tmp_path / "r"
    shutil.copytree(trained.runs[0].parents[3], results)
    run = results / trained.runs[0].relative_to(trained.runs[0].parents[3])
    learner = run / "checkpoints" / "000002" / "learner.npz"
    learner.write_bytes(learner.read_bytes()[:-100])
    fresh = Trainer(_config(results, resume=True))
    before = flatten_tree(fresh.states()[0])
    with pytest.raises(MotorsynergyError, match="truncated or corrupt"):
        fresh.restore()
    after = flatten_tree(fresh.states()[0])
    assert fresh.epoch == 0 and fresh.buffer.size == 0
    assert all(np.array_equal(before[k], after[k]) for k in before)


def test_existing_run_needs_resume_and_mismatch_is_refused(trained) -> None:
    results = trained.runs[0].parents[3]
    with pytest.raises(MotorsynergyError, match="--resume"):
        train(_config(results))
    with pytest.raises(MotorsynergyError, match="algo_config"):
        Trainer(_config(results, resume=True, algo_config=SACConfig(hidden=(8,), tau=0.01))).restore()
    # resuming a finished run to more epochs continues it
    runs = train(_config(results, resume=True, epochs=3))
    assert [e for e, _ in list_checkpoints(runs[0])][-1] == 3


class _NaNAfter(gymnasium.Wrapper):
    def __init__(self, env: gymnasium.Env, after: int) -> None:
        super().__init__(env)
        self.count, self.after = 0, after

    def step(self, action):
        obs, r, term, trunc, info = self.env.step(action)
        self.count += 1
        return obs, (float("nan") if self.count > self.after else r), term, trunc, info


def test_nan_loss_stops_run_and_keeps_last_good_checkpoint(tmp_path) -> None:
    env_id = "MotorsynergyTestNaNPendulum-v0"
    if env_id not in gymnasium.registry:
        after = 20 + 40 * 2 + 5  # warm-up + two epochs + 5: NaN rewards from the third epoch on
        gymnasium.register(env_id, entry_point=lambda: _NaNAfter(gymnasium.make("Pendulum-v1"), after=after))
    cfg = _config(tmp_path, env_id=env_id, epochs=4, algo="td3",
                  algo_config=TD3Config(hidden=(8,), variant="standard"))
    with pytest.raises(MotorsynergyError, match="non-finite critic_loss at epoch 3") as info:
        train(cfg)
    assert "000002" in str(info.value)
    run = tmp_path / "default" / env_id / "td3" / "seed-3"
    assert [e for e, _ in list_checkpoints(run)] == [1, 2]
    assert json.loads((run / "run.json").read_text())["status"] == "failed"
    assert np.isfinite(np.asarray(jax.tree.leaves(load_policy(run / "checkpoints" / "000002").params)[0])).all()


def test_a_shapes_only_template_rebuilds_the_tree_and_refuses_a_wrong_shape() -> None:
    from motorsynergy.rl.common.checkpoint import unflatten_like

    params = {"dense": {"kernel": np.ones((3, 2), np.float32), "bias": np.zeros(2, np.float32)}}
    template = jax.eval_shape(lambda: params)  # shapes and dtypes only, as load_policy builds it
    arrays = flatten_tree(params)
    back = unflatten_like(template, arrays, where="test")
    assert np.array_equal(back["dense"]["kernel"], params["dense"]["kernel"])
    wrong = {**arrays, "['dense']['kernel']": np.ones((2, 3), np.float32)}
    with pytest.raises(MotorsynergyError, match=r"float32\[2, 3\], expected float32\[3, 2\]"):
        unflatten_like(template, wrong, where="test")
    with pytest.raises(MotorsynergyError, match=r"float64\[3, 2\], expected float32\[3, 2\]"):
        unflatten_like(template, {**arrays, "['dense']['kernel']": np.ones((3, 2))}, where="test")
