"""Vectorised deterministic collection (motorsynergy.rollouts) on Gymnasium's HalfCheetah-v5."""

from __future__ import annotations

import numpy as np
import pytest

from motorsynergy import MotorsynergyError
from motorsynergy.rollouts import CollectConfig, reset_seeds_for, rollout
from motorsynergy.rundata import load_rollouts, save_rollouts
from rollout_helpers import make_cheetah, mlp_policy, rowwise_policy


def _single_episode(policy, seed, n_steps, max_steps=1000):
    """The same episode run alone, one unbatched policy call per step: the independent reference."""
    env = make_cheetah(max_steps)
    obs, _ = env.reset(seed=int(seed))
    acts, obs_list, energy, ori = [], [], [], []
    for _ in range(n_steps):
        action = np.asarray(policy(obs[None].astype(np.float32)))[0]
        obs, _, terminated, truncated, info = env.step(action)
        acts.append(action)
        obs_list.append(obs)
        energy.append(info["energy"])
        ori.append(info["ori_reward"])
        if terminated or truncated:
            break
    return np.array(acts), np.array(obs_list), np.array(energy), np.array(ori)


def test_batched_rollout_equals_each_episode_run_alone():
    seeds = np.array([11, 12, 13])
    n_steps = 40
    ro = rollout([make_cheetah() for _ in seeds], rowwise_policy, seeds, n_steps, epoch=5)
    assert ro.actions.shape == (3, n_steps, 6) and ro.observations.shape == (3, n_steps, 17)
    assert ro.epoch == 5 and list(ro.lengths) == [n_steps] * 3
    np.testing.assert_array_equal(ro.reset_seeds, seeds)
    for i, seed in enumerate(seeds):
        acts, obs, energy, ori = _single_episode(rowwise_policy, seed, n_steps)
        np.testing.assert_array_equal(ro.actions[i], acts)
        np.testing.assert_array_equal(ro.observations[i], obs)
        np.testing.assert_array_equal(ro.info["energy"][i], energy)
        np.testing.assert_array_equal(ro.info["ori_reward"][i], ori)
    # different seeds give different start states, hence different episodes
    assert not np.array_equal(ro.observations[0], ro.observations[1])
    # every scalar info term is stored; the vector one and the applied action are not per-step terms
    assert {"ori_reward", "energy", "reward_forward", "reward_ctrl", "x_position", "reward"} <= set(ro.info)
    assert "not_a_scalar" not in ro.info and "applied_action" not in ro.info


def test_repeating_a_collection_with_its_recorded_seeds_gives_identical_arrays(tmp_path):
    policy = mlp_policy()
    config = CollectConfig(n_episodes=4, n_steps=60, seed=123)
    first = rollout([make_cheetah() for _ in range(4)], policy, reset_seeds_for(config), config.n_steps)
    path = save_rollouts(tmp_path / "000001.npz", first)
    stored = load_rollouts(path)
    # fresh envs, seeds read back from the file
    again = rollout([make_cheetah() for _ in range(4)], policy, stored.reset_seeds, config.n_steps)
    for name in ("actions", "applied_actions", "observations", "lengths", "reset_seeds"):
        np.testing.assert_array_equal(getattr(again, name), getattr(stored, name), err_msg=name)
    assert set(again.info) == set(stored.info)
    for key in stored.info:
        np.testing.assert_array_equal(again.info[key], stored.info[key], err_msg=key)
    assert again.stats == stored.stats


def test_envs_can_be_reused_across_checkpoints():
    envs = [make_cheetah() for _ in range(2)]
    seeds = np.array([3, 4])
    rollout(envs, mlp_policy(seed=1), seeds, 30)  # another policy first: leaves the envs mid-episode
    reused = rollout(envs, rowwise_policy, seeds, 30)
    fresh = rollout([make_cheetah() for _ in range(2)], rowwise_policy, seeds, 30)
    np.testing.assert_array_equal(reused.observations, fresh.observations)


def test_stats_are_per_episode_sums_over_each_own_length():
    # episodes truncated at 7, 12 and 20 steps: padded with NaN, sums over each episode's own steps
    envs = [make_cheetah(max_steps=k, target_speed=2.0) for k in (7, 12, 20)]
    ro = rollout(envs, rowwise_policy, np.array([1, 2, 3]), 50)
    assert list(ro.lengths) == [7, 12, 20] and ro.actions.shape == (3, 20, 6)
    assert np.isnan(ro.actions[0, 7:]).all() and not np.isnan(ro.actions[0, :7]).any()
    assert np.isnan(ro.info["energy"][1, 12:]).all()
    ori = [ro.info["ori_reward"][i, :n].sum() + 2.0 * n for i, n in enumerate(ro.lengths)]
    energy = [ro.info["energy"][i, :n].sum() for i, n in enumerate(ro.lengths)]
    pure = [ro.info["reward_forward"][i, :n].sum() + 2.0 * n for i, n in enumerate(ro.lengths)]
    assert ro.stats["ori_return_mean"] == pytest.approx(np.mean(ori), rel=1e-12)
    assert ro.stats["ori_return_std"] == pytest.approx(np.std(ori), rel=1e-12)
    assert ro.stats["energy_mean"] == pytest.approx(np.mean(energy), rel=1e-12)
    assert ro.stats["pure_return_mean"] == pytest.approx(np.mean(pure), rel=1e-12)
    # the energy term itself, recomputed from the stored data: sum_i |a_i| |dtheta_i| > 0 while moving
    assert (ro.info["energy"][2, :20] >= 0).all() and ro.info["energy"][2, 1:20].sum() > 0


def test_applied_action_comes_from_info_else_the_clipped_action():
    policy = mlp_policy(scale=3.0)  # outputs beyond [-1, 1]
    with_info = rollout([make_cheetah()], policy, np.array([0]), 20)
    assert np.abs(with_info.actions).max() > 1.0  # raw policy outputs are kept as they are
    np.testing.assert_array_equal(with_info.applied_actions, np.clip(with_info.actions, -1, 1))
    import gymnasium

    plain = rollout([gymnasium.make("HalfCheetah-v5")], policy, np.array([0]), 20)  # no applied_action, no energy
    np.testing.assert_array_equal(plain.applied_actions, np.clip(plain.actions, -1, 1))
    assert plain.stats == {} and "reward" in plain.info


def test_bad_policy_and_seeds_are_reported():
    with pytest.raises(MotorsynergyError, match=r"expected \(2, 6\)"):
        rollout([make_cheetah(), make_cheetah()], lambda obs: np.zeros((2, 5)), np.array([0, 1]), 5)
    with pytest.raises(MotorsynergyError, match="one seed per env"):
        rollout([make_cheetah()], rowwise_policy, np.array([0, 1]), 5)
    with pytest.raises(MotorsynergyError, match="n_episodes"):
        CollectConfig(n_episodes=0)


def test_a_sync_vector_env_is_stepped_through_its_own_envs():
    import gymnasium

    vec = gymnasium.vector.SyncVectorEnv([make_cheetah, make_cheetah])
    from_vector = rollout(vec, rowwise_policy, np.array([5, 6]), 15)
    from_list = rollout([make_cheetah(), make_cheetah()], rowwise_policy, np.array([5, 6]), 15)
    np.testing.assert_array_equal(from_vector.observations, from_list.observations)
