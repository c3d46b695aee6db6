"""Task invariants: energy, work, gait coupling, targets, seeding, rewards, bad input, user agents."""

from __future__ import annotations

import math
import warnings

import gymnasium as gym
import numpy as np
import pytest

from motorsynergy import MotorsynergyError
from motorsynergy.bodies import HALF_CHEETAH_JOINTS
from motorsynergy.tasks import make, parse_overrides, register_agent, resolve
from motorsynergy.tasks.energy import cost_of_transport
from motorsynergy.tasks.targets import real_arm_target, toggled_height, vertical_arm_target


def _joint_qpos(env, names):
    m, d = env.unwrapped.model, env.unwrapped.data
    return np.array([d.qpos[m.joint(n).qposadr[0]] for n in names])


@pytest.mark.parametrize(
    "env_id",
    [
        "HalfCheetah-Energy0-v0",
        "FullCheetahHeavy-SymlossT-v4",
        "RealArm7dof-Energy0-v0",
        "AntRun-Energy0-v0",
        "HalfCheetahSquat4dof-EnergyAlt-v0",
    ],
)
def test_energy_and_work_match_an_independent_recomputation(env_id):
    env = make(env_id)
    env.reset(seed=3)
    u = env.unwrapped
    names = u.task_info.joint_names
    gear = np.array([u.model.actuator(i).gear[0] for i in range(u.model.nu)])
    rng = np.random.default_rng(0)
    for _ in range(20):
        before = _joint_qpos(env, names)
        _, _, _, _, info = env.step(rng.uniform(-1.3, 1.3, env.action_space.shape))
        dtheta = _joint_qpos(env, names) - before
        a = info["applied_action"]
        assert np.all(np.abs(a) <= 1.0)
        assert info["energy_work"] == pytest.approx(
            sum(abs(g * x * t) for g, x, t in zip(gear, a, dtheta, strict=True)), rel=1e-12
        )
        if "Squat" in env_id:
            expected = sum(t * t for t in dtheta)
        else:
            expected = sum(abs(x) * abs(t) for x, t in zip(a, dtheta, strict=True))
        assert info["energy"] == pytest.approx(expected, rel=1e-12, abs=1e-15)
        assert info["energy"] >= 0.0 and info["energy_work"] >= 0.0


def test_energy_is_exactly_zero_for_zero_action_at_rest():
    env = make("HalfCheetah-Energy0-v0")
    env.reset(seed=0)
    for _ in range(5):
        _, _, _, _, info = env.step(np.zeros(6))
        assert info["energy"] == 0.0 and info["energy_work"] == 0.0 and info["reward_ctrl"] == 0.0
    # The squat energy sum(dtheta^2) has no action factor: at rest (no gravity, springs at rest) it is 0 too.
    squat = make("HalfCheetahSquat6dof-EnergyAlt-v0")
    squat.reset(seed=0)
    u = squat.unwrapped
    u.model.opt.gravity[:] = 0.0
    u.data.qpos[:] = u.init_qpos
    u.data.qpos[1] = 1.0  # lift the torso off the floor: no contacts
    u.data.qvel[:] = 0.0
    _, _, _, _, info = squat.step(np.zeros(6))
    assert info["energy"] == 0.0


def test_cost_of_transport_is_work_over_weight_times_distance():
    env = make("HalfCheetah-Energy0-v0")
    env.reset(seed=1)
    x0 = env.unwrapped.data.qpos[0]
    work = 0.0
    for _ in range(30):
        _, _, _, _, info = env.step(np.full(6, 0.5))
        work += info["energy_work"]
    expected = work / (14.0 * 9.81 * abs(info["x_position"] - x0))
    assert info["cost_of_transport"] == pytest.approx(expected, rel=1e-9)
    assert math.isnan(cost_of_transport(1.0, 0.0, 1.0))


@pytest.mark.parametrize("env_id", ["FullCheetahHeavy-SymlossG-v4", "FullCheetahHeavy-SymlossT-v6"])
def test_gait_coupling_makes_halves_equal_or_opposite(env_id):
    env = make(env_id)
    env.reset(seed=0)
    assert env.unwrapped.task_info.gait == ("gallop" if "G" in env_id else "trot")
    rng = np.random.default_rng(1)
    for _ in range(10):
        raw = rng.uniform(-1, 1, 12)
        a = env.step(raw)[4]["applied_action"]
        np.testing.assert_array_equal(a[:6], raw[:6])
        np.testing.assert_array_equal(a[6:], a[:6] if "G" in env_id else -a[:6])
    # with the coupling, the body's right legs actually follow: joint angles stay mirrored from a mirrored start
    u = env.unwrapped
    u.data.qpos[3:9] = u.data.qpos[9:15] = 0.0
    u.data.qvel[3:9] = u.data.qvel[9:15] = 0.0
    for _ in range(20):
        env.step(rng.uniform(-1, 1, 12))
    left, right = u.data.qpos[3:9], u.data.qpos[9:15]
    if "G" in env_id:  # same torques, same planar dynamics: exactly in phase
        np.testing.assert_allclose(left, right, atol=1e-9)


def test_trotv2_phase_delay_and_soft_penalty():
    env = make("FullCheetahHeavy", gait="trotv2")
    env.reset(seed=0)
    raw = np.linspace(-1, 1, 12)
    a = env.step(raw)[4]["applied_action"]
    np.testing.assert_array_equal(a[9:12], raw[0:3])
    np.testing.assert_array_equal(a[6:9], raw[3:6])
    delayed = make("FullCheetahHeavy", gait="gallop", phase_delay=3)
    lefts = [np.full(6, 0.1 * (k + 1)) for k in range(6)]
    for _episode in range(2):  # the history starts empty after every reset
        delayed.reset(seed=0)
        out = [delayed.step(np.concatenate([left, np.zeros(6)]))[4]["applied_action"] for left in lefts]
        for k in range(6):
            # the left action of 3 steps earlier; before the history is full, the current one (reference)
            np.testing.assert_array_equal(out[k][6:], lefts[k - 3] if k >= 3 else lefts[k])
            np.testing.assert_array_equal(out[k][:6], lefts[k])
    soft = make("FullCheetahHeavy", gait="gallop", soft_gait_penalty_weight=0.5, soft_gait_target=1.0)
    soft.reset(seed=0)
    raw = np.zeros(12)
    raw[6:9] = 0.5  # sum |aR - aL| = 1.5
    info = soft.step(raw)[4]
    np.testing.assert_array_equal(info["applied_action"], raw)  # the soft penalty replaces the coupling
    assert info["reward_gait"] == pytest.approx(-0.5 * abs(1.5 - 1.0))
    with pytest.raises(MotorsynergyError, match="12 actuators"):
        make("HalfCheetah", gait="trot")


def test_speed_task_reports_true_velocity():
    env = make("FullCheetahHeavy-Energy0-v4")
    env.reset(seed=0)
    assert env.unwrapped.task_info.target_speed == 3.0
    x = env.unwrapped.data.qpos[0]
    info = env.step(np.zeros(12))[4]
    v = (info["x_position"] - x) / 0.05
    assert info["forward_velocity"] == pytest.approx(v)
    assert info["reward_forward"] == pytest.approx(-abs(v - 3.0))
    assert info["forward_term"] == info["reward_forward"]  # the reference's overwritten x_velocity key


@pytest.mark.parametrize(("env_id", "vertical"), [("VA6dof-Energy0-v0", True), ("RealArm7dof-Energy0-v2", False)])
def test_arm_target_follows_closed_form_and_reward_uses_pre_step_state(env_id, vertical):
    env = make(env_id)
    obs, _ = env.reset(seed=0)
    u = env.unwrapped
    tip = u.model.body("fingertip").id
    base = (0.15, 0.01, -0.1) if vertical else (0.25, 0.01, 0.3)
    np.testing.assert_allclose(u._target, base)  # the target sits at its base until the first step
    rng = np.random.default_rng(0)
    for k in range(1, 60):
        tip_before = u.data.xpos[tip].copy()
        target_before = u._target.copy()
        obs, _, _, _, info = env.step(rng.uniform(-1, 1, env.action_space.shape))
        t = 0.02 * k
        if vertical:
            s = 0.15 * math.sin(1.5 * t)
            expected = [0.15 + s * math.sin(math.radians(25)), 0.01, -0.1 + s * math.cos(math.radians(25)) + 0.01]
        else:
            expected = [
                0.25 + 0.10 - 0.22 * math.sin(0.8 * math.pi * t),
                0.01 - 0.18 * math.cos(0.8 * math.pi * t),
                0.4,
            ]
        np.testing.assert_allclose(u._target, expected, atol=1e-12)
        distance = float(np.linalg.norm(tip_before - target_before))
        assert info["reward_dist"] == pytest.approx(-5.0 * distance)
        assert info["pure_dist"] == pytest.approx(-distance)
        delta = u.data.xpos[tip] - u._target
        np.testing.assert_allclose(obs[-2:] if vertical else obs[-3:], delta[[0, 2]] if vertical else delta)
    np.testing.assert_allclose(vertical_arm_target(1.0), vertical_arm_target(1.0 + 2 * math.pi / 1.5))
    np.testing.assert_allclose(real_arm_target(0.3, 0.1), real_arm_target(0.3 + 2.5, 0.1))


def test_real_arm_reset_hangs_down_and_costs_split_by_segment():
    env = make("RealArm7dof-Energy0-v0", reset_noise_scale=0.0, reset_qvel_scale=0.0)
    env.reset(seed=0)
    u = env.unwrapped
    np.testing.assert_allclose(u.data.xpos[u.model.body("fingertip").id], [-0.15, 0.0, -0.10], atol=2e-3)
    a = np.array([0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7])
    info = env.step(a)[4]
    assert info["reward_shoulder"] == pytest.approx(-(0.01 + 0.04 + 0.09))
    assert info["reward_wrist"] == 0.0
    minE = make("RealArm5dofMinE-Energy0-v0")
    minE.reset(seed=0)
    info = minE.step(np.full(5, 0.5))[4]
    assert info["reward_min_effort"] == pytest.approx(-0.5 * 5 * 0.25)
    assert info["ori_reward"] == pytest.approx(
        info["reward_dist"] + info["reward_shoulder"] + info["reward_wrist"]
    )


def test_squat_target_toggles_every_75_steps():
    env = make("HalfCheetahSquat2dof-EnergyAlt-v0")
    env.reset(seed=0)
    seen = [env.step(np.zeros(2))[4]["z_target"] for _ in range(160)]  # target used by each step's reward
    assert seen == [toggled_height(k, (0.25, 0.7)) for k in range(160)]
    assert seen[74] == 0.25 and seen[75] == 0.7 and seen[150] == 0.25
    obs, _ = env.reset(seed=0)
    u = env.unwrapped
    phi = u.data.qpos[2]  # rooty pitch: the torso capsule's row 3 is (cos, 0, sin)
    np.testing.assert_allclose(obs[-4:-1], [math.cos(phi), 0.0, math.sin(phi)], atol=1e-12)
    assert obs[-1] == pytest.approx(u.data.xpos[u.model.body("torso").id, 2] - 0.25)
    assert make("HalfCheetahSquat2dof", horizontal_penalty_weight=0.0).observation_space.shape == (10,)


def test_ant_squat_target_and_contact_options():
    env = make("AntSquaT-Energy0-v0")
    env.reset(seed=0)
    u = env.unwrapped
    assert u._target[2] == 1.2
    for _ in range(75):
        obs, _, _, _, info = env.step(np.zeros(8))
    assert u._target[2] == 0.3 and u._target[0] == pytest.approx(u.data.qpos[0])
    assert np.all(obs[30:120] == 0.0) and info["reward_contact"] == 0.0  # reference: cfrc_ext is zero
    phys = make("AntRun-Energy0-v0", contact_forces="physical")
    phys.reset(seed=0)
    for _ in range(40):  # fall from z = 1.4 onto the floor
        obs, _, _, _, info = phys.step(np.zeros(8))
    assert np.any(obs[27:] != 0.0) and info["reward_contact"] < 0.0


def test_same_seed_same_trajectory_and_task_info():
    def rollout(seed):
        env = make("FullCheetahHeavy-SymlossG-v4")
        obs, _ = env.reset(seed=seed)
        env.action_space.seed(seed)
        out = [obs]
        for _ in range(50):
            out.append(env.step(env.action_space.sample())[0])
        return np.array(out)

    np.testing.assert_array_equal(rollout(7), rollout(7))
    assert not np.array_equal(rollout(7), rollout(8))
    info = make("FullCheetahHeavy-SymlossG-v4").unwrapped.task_info
    assert (info.analysis_agent, info.pure_reward_key, info.n_joints, info.dt) == (
        "FCheavy",
        "reward_forward",
        12,
        0.05,
    )
    with pytest.raises(AttributeError):
        info.n_joints = 3  # frozen


def test_parametric_make_and_gymnasium_make():
    env = make("HalfCheetah", joints=["bthigh", "bshin", "fthigh"], mass_scale=2, energy_weight=0.3)
    u = env.unwrapped
    assert env.action_space.shape == (3,) and env.observation_space.shape == (11,)
    assert float(u.model.body_mass.sum()) == pytest.approx(28.0)
    assert u.task_info.env_id == "HalfCheetah" and u.energy_weight == 0.3
    assert u.task_info.analysis_agent == "HC3dof"
    env.reset(seed=0)
    info = env.step(np.ones(3))[4]
    assert info["reward_energy"] == pytest.approx(-0.3 * info["energy"])
    g = gym.make("motorsynergy/HalfCheetah-EnergyTwo-v0")
    assert g.unwrapped.energy_weight == 2.0 and g.spec.max_episode_steps == 1000
    import motorsynergy

    assert motorsynergy.make("VA-Energy0-v0").observation_space.shape == (8,)
    assert parse_overrides(['joints=["bthigh"]', "gait=trot"]) == {"joints": ["bthigh"], "gait": "trot"}


def test_bad_input_errors():
    with pytest.raises(MotorsynergyError, match="HalfCheetah-Energy0-v0"):
        resolve("HalfCheetah-Enrgy0-v0")
    with pytest.raises(MotorsynergyError, match="closest"):
        make("RealArm7dof-Energy0-v99")
    env = make("HalfCheetah-Energy0-v0")
    env.reset(seed=0)
    with pytest.raises(MotorsynergyError, match=r"shape \(6,\).*got shape \(5,\)"):
        env.step(np.zeros(5))
    with pytest.raises(MotorsynergyError, match="NaN"):
        env.step(np.array([0, 0, np.nan, 0, 0, 0]))
    with pytest.raises(MotorsynergyError, match=r"closest.*energy_weight"):
        make("HalfCheetah", energy_weigth=1.0)
    with pytest.raises(MotorsynergyError, match="contact_forces"):
        make("AntRun-Energy0-v0", contact_forces="magic")


def test_register_agent_from_user_xml(tmp_path):
    from motorsynergy.bodies._spec import gymnasium_asset

    xml = tmp_path / "my_cheetah.xml"
    xml.write_text(gymnasium_asset("half_cheetah.xml").read_text().replace('gear="30"', 'gear="45"'))
    spec = register_agent(
        "MyCheetah-Energy0-v0",
        family="run",
        body="xml",
        path=str(xml),
        ctrl_cost_weight=0.05,
        energy_weight=0.5,
        overwrite=True,
    )
    assert spec.analysis_agent == "MyCheetah"
    env = gym.make("motorsynergy/MyCheetah-Energy0-v0")
    assert env.observation_space.shape == (17,) and env.unwrapped.model.actuator_gear[5, 0] == 45
    assert env.unwrapped.task_info.joint_names == HALF_CHEETAH_JOINTS
    env.reset(seed=0)
    info = env.step(np.ones(6))[4]
    assert info["reward_ctrl"] == pytest.approx(-0.05 * 6)
    bad = tmp_path / "bad.xml"
    bad.write_text(
        "<mujoco><worldbody><body><geom size='.1'/></body></worldbody><actuator><motor joint='x'/>"
        "</actuator></mujoco>"
    )
    with pytest.raises(MotorsynergyError, match=r"bad\.xml"):
        register_agent("Bad-Energy0-v0", family="run", body="xml", path=str(bad))


@pytest.mark.parametrize(
    ("env_id", "z_rest"),
    [
        ("HalfCheetahSquat6dof-EnergyAlt-v0", 0.57),
        ("HalfCheetahSquat4dof-EnergyAlt-v0", 0.55),
        ("HalfCheetahSquat2dof-EnergyAlt-v0", 0.58),
        ("AntRun-Energy0-v0", 0.32),
    ],
)
def test_resting_torso_height_matches_spec(env_id, z_rest):
    """Zero control, no reset noise: the torso settles where the reference models did."""
    env = make(env_id, reset_noise_scale=0.0)
    env.reset(seed=0)
    for _ in range(150):
        env.step(np.zeros(env.action_space.shape))
    u = env.unwrapped
    assert u.data.xpos[u.model.body("torso").id][2] == pytest.approx(z_rest, abs=0.006)


def test_target_workspaces_match_spec():
    t = 0.02 * np.arange(1, 1001)
    va = np.array([vertical_arm_target(x) for x in t])
    assert va[:, 0].min() == pytest.approx(0.087, abs=1e-3) and va[:, 0].max() == pytest.approx(0.213, abs=1e-3)
    assert va[:, 2].min() == pytest.approx(-0.226, abs=1e-3) and va[:, 2].max() == pytest.approx(0.046, abs=1e-3)
    dist = np.linalg.norm(va - [0.0, 0.01, -0.005], axis=1)
    assert np.mean(dist > 0.21) == pytest.approx(0.39, abs=0.01)  # beyond the 4/6/8-dof reach
    assert np.mean(dist > 0.22) == pytest.approx(0.19, abs=0.01)  # beyond the 2-dof reach
    for pcx, max_dist, unreachable in ((0.05, 0.699, 0.0), (0.10, 0.747, 0.24), (0.20, 0.844, 0.43)):
        ra = np.array([real_arm_target(x, pcx) for x in t])
        dist = np.linalg.norm(ra - [-0.15, 0.0, 0.6], axis=1)
        assert dist.max() == pytest.approx(max_dist, abs=1e-3)
        assert np.mean(dist > 0.6996) == pytest.approx(unreachable, abs=0.01)


@pytest.mark.parametrize(
    "env_id",
    ["HalfCheetah-Energy0-v0", "FullCheetahHeavy-SymlossT-v4", "VA4dof-Energy0-v0", "AntSquaT-Energy0-v0"],
)
def test_gymnasium_env_checker_passes(env_id):
    from gymnasium.utils.env_checker import check_env

    with warnings.catch_warnings():
        warnings.simplefilter(
            "error"
        )  # any checker warning fails the test, except unbounded Boxes (as Gymnasium's)
        warnings.filterwarnings("ignore", message=".*infinity.*")
        check_env(make(env_id).unwrapped, skip_render_check=True)


def test_half_cheetah_matches_gymnasium_half_cheetah_v5():
    """The reference half_cheetah.xml is Gymnasium's ('Cheetah bodies' in docs/reference.md): same dynamics."""
    ours, ref = make("HalfCheetah-Energy0-v0"), gym.make("HalfCheetah-v5")
    ours.reset(seed=0)
    ref.reset(seed=0)
    u, r = ours.unwrapped, ref.unwrapped
    np.testing.assert_allclose(u.model.body_mass, r.model.body_mass, atol=1e-12)
    np.testing.assert_allclose(u.model.body_inertia, r.model.body_inertia, atol=1e-12)
    r.set_state(u.data.qpos.copy(), u.data.qvel.copy())
    rng = np.random.default_rng(0)
    for _ in range(20):  # the dynamics are chaotic: 1e-16 differences grow, so compare a short stretch
        a = rng.uniform(-1, 1, 6)
        obs, _, _, _, info = ours.step(a)
        obs_ref, reward_ref, _, _, _ = ref.step(a)
        np.testing.assert_allclose(obs, obs_ref, atol=1e-9)
        assert info["ori_reward"] == pytest.approx(reward_ref, abs=1e-9)
