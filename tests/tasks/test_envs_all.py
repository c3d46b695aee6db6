"""Every registered id: builds, runs random steps (1000 for each paper id and the first id of every domain, 200 for
the other variants), never terminates unless it is a gym-v3 walker, has the reference sizes, terms sum."""

from __future__ import annotations

import numpy as np
import pytest

from motorsynergy.tasks import ENV_SPECS, env_ids, make

# (n actions, obs size) of every paper id family in the reference.
SPEC_SIZES = {
    "HalfCheetah": (6, 17),
    "HalfCheetahHeavy": (6, 17),
    "FullCheetah": (12, 29),
    "FullCheetahHeavy": (12, 29),
    "VA": (2, 8),
    "VA4dof": (4, 14),
    "VA6dof": (6, 20),
    "VA8dof": (8, 26),
    "RealArm3dof": (3, 12),
    "RealArm4dof": (4, 15),
    "RealArm5dof": (5, 18),
    "RealArm6dof": (6, 21),
    "RealArm7dof": (7, 24),
    "HalfCheetahSquat2dof": (2, 13),
    "HalfCheetahSquat4dof": (4, 17),
    "HalfCheetahSquat6dof": (6, 21),
    "HalfCheetah2dof": (2, 9),
    "HalfCheetah4dof": (4, 13),
    "AntRun": (8, 111),
    "AntSquaT": (8, 123),
    "AntSquaTRedundant": (8, 123),
    "Walker2d": (6, 17),
    "Ant": (8, 111),
    "AntHeavy": (8, 111),
    "Humanoid": (17, 376),
}
TUTORIAL_IDS = """HalfCheetah-Energy0-v0 HalfCheetahHeavy-Energy0-v0 FullCheetah-Energy0-v0 VA-Energy0-v0
VA4dof-Energy0-v0 VA6dof-Energy0-v0 VA8dof-Energy0-v0 RealArm3dof-Energy0-v0 RealArm4dof-Energy0-v0
RealArm5dof-Energy0-v0
RealArm6dof-Energy0-v0 RealArm7dof-Energy0-v0 RealArm7dof-Energy0-v1 RealArm7dof-Energy0-v2 RealArm7dof-Energy0-v9
RealArm7dof-Energy0-v3 RealArm7dof-Energy0-v5 RealArm7dof-Energy0-v4 HalfCheetahSquat2dof-EnergyAlt-v0
HalfCheetahSquat4dof-EnergyAlt-v0 HalfCheetahSquat6dof-EnergyAlt-v0 HalfCheetah2dof-Energy0-v0
HalfCheetah4dof-Energy0-v0 AntRun-Energy0-v0 AntSquaT-Energy0-v0 AntSquaTRedundant-Energy0-v0
FullCheetahHeavy-Energy0-v4 FullCheetahHeavy-SymlossG-v4 FullCheetahHeavy-SymlossT-v4 FullCheetahHeavy-SymlossT-v6
FullCheetahHeavy-SymlossG-v6 FullCheetahHeavy-MinSpringG-v4 FullCheetahHeavy-ExSpringG-v4
HalfCheetah-EnergyPoint1-v0 HalfCheetah-EnergyPoint5-v0 HalfCheetah-EnergyOne-v0 HalfCheetah-EnergyOnePoint5-v0
HalfCheetah-EnergyTwo-v0 HalfCheetah-EnergyFour-v0 HalfCheetah-EnergySix-v0 HalfCheetah-Energyz-v0""".split()


def test_every_tutorial_and_table_id_is_registered():
    missing = [i for i in TUTORIAL_IDS if i not in ENV_SPECS]
    assert missing == []
    assert {"P1", "P2", "P3"} == {s.paper for s in ENV_SPECS.values()} - {""}


def _long_runs() -> set[str]:
    """Paper ids and the first id of each domain: they run 1000 steps, the other variants 200."""
    first: dict[str, str] = {}
    for env_id in env_ids():
        first.setdefault(env_id.split("-", 1)[0], env_id)
    return set(first.values()) | {i for i in env_ids() if ENV_SPECS[i].paper}


LONG_RUNS = _long_runs()


@pytest.mark.parametrize("env_id", env_ids())
def test_env_runs_random_steps(env_id):
    steps = 1000 if env_id in LONG_RUNS else 200
    terminating = ENV_SPECS[env_id].family == "locomotion"
    env = make(env_id)
    obs, info = env.reset(seed=0)
    env.action_space.seed(0)
    task = env.unwrapped.task_info
    domain = env_id.split("-", 1)[0]
    if domain in SPEC_SIZES:
        assert (task.n_joints, obs.shape[0]) == SPEC_SIZES[domain]
    assert env.action_space.shape == (task.n_joints,) and obs.shape == env.observation_space.shape
    reset_keys = set(info)
    assert "x_position" in reset_keys
    for step in range(steps):
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        assert terminating or not terminated
        assert truncated == (step == 999)
        terms = [v for k, v in info.items() if k.startswith("reward_")]
        assert reward == sum(terms)  # exactly: the env sums its signed terms in info order
        assert info["energy"] >= 0.0
        if terminated:
            break
    assert np.all(np.isfinite(obs))
    assert reset_keys <= set(info)  # reset() returns state keys that step() has too
    assert info["ori_reward"] == pytest.approx(reward - info["reward_energy"] - info.get("reward_min_effort", 0.0))
    assert info["applied_action"].shape == (task.n_joints,)
    if task.pure_reward_key is not None:
        assert task.pure_reward_key in info
    env.close()
