"""SynergyActionWrapper: action space, mapping, bounds, errors; make(id, synergies=W); synergy_basis sources."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest

import motorsynergy
from motorsynergy.errors import MotorsynergyError
from motorsynergy.experiments.synergy_space import parse_source, synergy_basis
from motorsynergy.tasks.synergy_space import SynergyActionWrapper

W = np.array([[1.0, 0.0, 0.5, 0.0, 0.0, -0.5], [0.0, 0.8, 0.0, 0.4, 0.0, 0.0]])


def test_make_with_synergies_has_a_k_dim_space_and_maps_through_w():
    env = motorsynergy.make("HalfCheetah-Energy0-v0", synergies=W.tolist(), synergy_mean=[0.1] * 6,
                            synergy_scale=[0.5, 2.0])
    assert env.action_space == gymnasium.spaces.Box(-1.0, 1.0, (2,), np.float32)
    assert env.unwrapped.task_info.n_joints == 6
    env.reset(seed=0)
    z = np.array([0.4, -0.5])
    _, _, _, _, info = env.step(z)
    expected = np.clip(0.1 + 0.4 * 0.5 * W[0] - 0.5 * 2.0 * W[1], -1, 1)  # mu + (s * z) W, clipped
    np.testing.assert_allclose(info["applied_action"], expected, atol=1e-6)
    _, _, _, _, info = env.step(np.array([5.0, 5.0]))  # activations clipped to 1, joints to the bounds
    np.testing.assert_allclose(info["applied_action"], np.clip(0.1 + 0.5 * W[0] + 2.0 * W[1], -1, 1), atol=1e-6)
    assert np.abs(info["applied_action"]).max() <= 1.0
    env.close()
    plain = gymnasium.make("motorsynergy/HalfCheetah-Energy0-v0")
    assert plain.action_space.shape == (6,)  # no synergies: the joint space, unchanged
    plain.close()


def test_default_scale_drives_the_largest_joint_to_its_bound_and_other_bounds_are_mapped():
    env = SynergyActionWrapper(gymnasium.make("Pendulum-v1"), [[0.5]])  # bounds [-2, 2]
    assert env.scale.tolist() == [2.0]  # 1 / max|W|
    assert env.action(np.array([1.0])).tolist() == [2.0]
    assert env.action(np.array([-0.25])).tolist() == [-0.5]
    env.close()


def test_bad_synergies_are_refused():
    with pytest.raises(MotorsynergyError, match=r"\(k, 6\)"):
        motorsynergy.make("HalfCheetah-Energy0-v0", synergies=[[1.0, 0.0]])
    with pytest.raises(MotorsynergyError, match="all zeros"):
        motorsynergy.make("HalfCheetah-Energy0-v0", synergies=[[0.0] * 6])
    with pytest.raises(MotorsynergyError, match="need synergies"):
        motorsynergy.make("HalfCheetah-Energy0-v0", synergy_mean=[0.0] * 6)
    env = motorsynergy.make("HalfCheetah-Energy0-v0", synergies=W)
    env.reset(seed=0)
    with pytest.raises(MotorsynergyError, match="expected 2 synergy activations"):
        env.step(np.zeros(3))
    env.close()


def test_synergy_basis_from_data_a_run_and_a_file(tmp_path):
    from motorsynergy.cli import main
    from motorsynergy.rundata import Rollouts, rollout_path, save_rollouts
    from motorsynergy.synergy import spatial_synergy

    rng = np.random.default_rng(0)
    data = rng.standard_normal((10, 100, 2)) @ W * 0.3 + 0.05
    basis = synergy_basis(data, 2)
    dec = spatial_synergy(data)
    np.testing.assert_allclose(basis["synergies"], dec.synergies[:2])
    np.testing.assert_allclose(basis["synergy_mean"], data.reshape(-1, 6).mean(0))
    np.testing.assert_allclose(basis["synergy_scale"], np.abs(dec.activations[..., :2]).reshape(-1, 2).max(0))
    assert len(synergy_basis(data)["synergies"]) == 2  # default k: VAF >= 90 % (rank-2 data)

    run = tmp_path / "run"
    for epoch, scale in ((10, 1.0), (20, 2.0)):
        ro = Rollouts(actions=data * scale, observations=np.zeros((10, 100, 1)), lengths=np.full(10, 100),
                      epoch=epoch)
        save_rollouts(rollout_path(run, epoch), ro)
    last, first = synergy_basis(run, 2), synergy_basis(f"{run}:10", 2)
    np.testing.assert_allclose(last["synergy_scale"], 2 * np.asarray(first["synergy_scale"]))
    assert parse_source(f"{run}:10") == (run, 10)
    with pytest.raises(MotorsynergyError, match="no rollouts of epoch 30"):
        synergy_basis(f"{run}:30")

    np.save(tmp_path / "d.npy", data)
    assert main(["synergy", str(tmp_path / "d.npy"), "--type", "spatial", "--save-synergies",
                 str(tmp_path / "s.npz"), "--k", "2"]) == 0
    from_file = synergy_basis(tmp_path / "s.npz")
    np.testing.assert_allclose(from_file["synergies"], basis["synergies"])
    np.testing.assert_allclose(from_file["synergy_scale"], basis["synergy_scale"])
    with pytest.raises(MotorsynergyError, match="not a run folder"):
        synergy_basis(tmp_path / "nothing")
