"""The synergy settings table against the tasks layer: for every shipped env id's analysis agent, the
action dimension matches, and the distance rule's x_speed_index reads the root x velocity qvel[0] from
the observation. (The synergy library itself never imports tasks; only this test does.)"""

from __future__ import annotations

import numpy as np
import pytest

from motorsynergy.synergy import analysis_settings

registry = pytest.importorskip("motorsynergy.tasks.registry")


def _one_id_per_agent() -> dict[str, str]:
    """The package's own ids (the id table), not agents that other tests register (e.g. a user's XML)."""
    from motorsynergy.tasks.ids import ID_TABLE

    shipped = {row.env_id for row in ID_TABLE}
    ids: dict[str, str] = {}
    for env_id, spec in sorted(registry.ENV_SPECS.items()):
        if env_id in shipped:
            ids.setdefault(spec.analysis_agent, env_id)
    return ids


def test_settings_match_every_registered_agent():
    import motorsynergy.tasks as tasks

    checked = 0
    for agent, env_id in _one_id_per_agent().items():
        settings = analysis_settings(agent)
        env = tasks.make(env_id)
        try:
            assert env.unwrapped.task_info.n_joints == settings.n_joints, (agent, env_id)
            if settings.window == "distance":
                env.reset(seed=0)
                for _ in range(3):
                    obs, *_ = env.step(env.action_space.sample())
                assert obs[settings.x_speed_index] == pytest.approx(float(env.unwrapped.data.qvel[0])), env_id
                assert not np.isclose(obs[settings.x_speed_index], 0.0)
            checked += 1
        finally:
            env.close()
    assert checked >= 20
