"""The synergy settings table against the tasks layer: for every shipped env id's analysis agent, the
action dimension matches, and the distance rule's x_speed_index reads the root x velocity qvel[0] from
the observation and equals the recorded ``root_x_velocity`` info term bit for bit. (The synergy library
itself never imports tasks; only this test does.)"""

from __future__ import annotations

import numpy as np
import pytest

from motorsynergy.infokeys import ROOT_X_VELOCITY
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
                    obs, _, _, _, info = env.step(env.action_space.sample())
                assert obs[settings.x_speed_index] == pytest.approx(float(env.unwrapped.data.qvel[0])), env_id
                # the analysis contract: the recorded term is the observation entry the reference read, exactly
                assert info[ROOT_X_VELOCITY] == obs[settings.x_speed_index], env_id
                assert not np.isclose(obs[settings.x_speed_index], 0.0)
            checked += 1
        finally:
            env.close()
    assert checked >= 20


def test_the_distance_window_reads_the_recorded_velocity_not_the_observation_index():
    """Planted: the info term drives the window; without it (older files) the observation index does, the same
    numbers when both hold the same velocity; with neither, a clear error."""
    from motorsynergy.rundata import Rollouts
    from motorsynergy.synergy.checkpoint_analysis import analyze_checkpoint

    rng = np.random.default_rng(0)
    n, t = 4, 1000
    actions = rng.uniform(-1, 1, size=(n, t, 6))
    speed = np.full((n, t), 2.5)  # 500 velocity-steps from step 200 -> a window of 200 steps
    observations = np.zeros((n, t, 17))
    observations[:, :, 8] = 5.0  # 100 steps, if the observation index were read
    settings = analysis_settings("HC").replace(n_episodes=n, n_components=3)
    with_info = Rollouts(actions, observations, np.full(n, t), 1, info={ROOT_X_VELOCITY: speed})
    assert analyze_checkpoint(with_info, settings).window.length == 200
    without = Rollouts(actions, observations, np.full(n, t), 1)
    assert analyze_checkpoint(without, settings).window.length == 100
    observations[:, :, 8] = 2.5
    a = analyze_checkpoint(with_info, settings)
    b = analyze_checkpoint(Rollouts(actions, observations, np.full(n, t), 1), settings)
    assert a.window == b.window and np.array_equal(a.spatiotemporal.vaf, b.spatiotemporal.vaf)
    from motorsynergy.errors import MotorsynergyError

    with pytest.raises(MotorsynergyError, match="root_x_velocity"):
        analyze_checkpoint(without, settings.replace(x_speed_index=None))
