"""Reward terms (tasks/terms.py): weighed and summed in the declared order, P without energy, keys present."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from motorsynergy import infokeys as keys
from motorsynergy.tasks import make, terms


def test_sum_terms_matches_the_hand_formula_bit_for_bit():
    env = SimpleNamespace(forward_reward_weight=1.0, ctrl_cost_weight=0.1, energy_weight=0.3,
                          min_effort_weight=0.05)
    rng = np.random.default_rng(0)
    for _ in range(200):
        run, ctrl, energy, effort = rng.normal(size=4) * 10 ** rng.uniform(-3, 3, 4)
        info: dict = {}
        reward = terms.sum_terms(env, [(terms.FORWARD, run), (terms.CTRL, ctrl), (terms.MIN_EFFORT, effort),
                                       (terms.ENERGY, energy)], info)
        p = 1.0 * run + -0.1 * ctrl
        assert info[keys.ORI_REWARD] == p  # P: the terms in P, in order (energy and effort are not)
        assert reward == (p + -0.05 * effort) + -0.3 * energy  # exactly the families' old formulas
        assert info[keys.REWARD_ENERGY] == -0.3 * energy and info[keys.REWARD_MIN_EFFORT] == -0.05 * effort


def test_a_term_without_weight_is_its_raw_value_and_the_energy_term_is_declared_once():
    assert terms.SURVIVE.value(SimpleNamespace(), -5.0) == -5.0
    assert not terms.ENERGY.in_performance and not terms.MIN_EFFORT.in_performance
    assert terms.ENERGY.weight == "energy_weight" and terms.ENERGY.sign == -1.0


@pytest.mark.parametrize("env_id", [
    "HalfCheetah-Energy0-v0", "FullCheetahHeavy-SymlossG-v4", "VA4dof-Energy0-v0", "AntHeavy-Energy0-v0",
    "Walker2d-Energy0-v0", "HalfCheetahSquat6dof-Energy0-v0",
])
def test_every_family_reports_its_terms_and_p_is_the_reward_without_energy(env_id):
    env = make(env_id, energy_weight=0.7)
    env.reset(seed=3)
    for _ in range(5):
        _, reward, _, _, info = env.step(env.action_space.sample())
        parts = {k: v for k, v in info.items() if k.startswith("reward_")}
        assert keys.REWARD_ENERGY in parts and keys.REWARD_CTRL in parts
        outside = parts[keys.REWARD_ENERGY] + parts.get(keys.REWARD_MIN_EFFORT, 0.0)
        assert info[keys.ORI_REWARD] + outside == pytest.approx(reward, rel=1e-12, abs=1e-12)
        assert sum(parts.values()) == pytest.approx(reward, rel=1e-12, abs=1e-12)
        assert parts[keys.REWARD_ENERGY] == pytest.approx(-0.7 * info[keys.ENERGY], rel=1e-15)
