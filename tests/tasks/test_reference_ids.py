"""The reference's other working ids (docs/bodies.md, 'Registered ids'): each is registered, and what makes it
distinct (body numbers, coupling, reward term, termination) equals a hand computation or an independent model."""

from __future__ import annotations

import math
import warnings

import gymnasium as gym
import mujoco
import numpy as np
import pytest

from motorsynergy.tasks import ENV_SPECS, make
from motorsynergy.tasks.gait import soft_gait_residual

# The FullCheetahHeavy ids the reference registered (its registration list), version suffixes per task.
_FCH_IDS = {
    "Energy0": "0 00 1 2 25 3 4 45 5 6 65", "SymlossG": "0 1 2 3 4 5 6", "SymlossT": "0 1 2 3 4 5 6 7 8",
    "SymlossGfblr": "0", "SymlossGc": "0 2 4 6", "MinSpringGc": "0 2 4 6", "ExSpringGc": "0 2 4 6",
    "SymlossGphase": "0 4", "MinSpringGphase": "4", "ExSpringGphase": "4", "MinSpringG": "0 2 4 6",
    "MinSpringT": "0 2 4 6", "ExSpringG": "0 2 4 6", "ExSpringT": "0 2 4 6", "MinSpring": "0 00 2 25 4 45 6 65",
    "LessSpring": "0 2 4 6", "MoreSpring": "0 2 4 6",
    "ExSpring": "0 00 2 21 25 210 4 41 45 410 6 61 65 610", "SymPenG": "0 1 2 3 4 5 6 7", "SymPenT": "0 1",
    "RealFC": "1 2 3 4 5 6", "RealFCT": "1 2 3 4 5 6", "RealFCG": "1 2 3 4 5 6",
}  # fmt: skip
OTHER_IDS = [f"FullCheetahHeavy-{task}-v{v}" for task, vs in _FCH_IDS.items() for v in vs.split()]
OTHER_IDS += [f"Walker2d-{t}-v0" for t in "Energy0 EnergyPoint5 EnergyOne EnergyOnePoint5 EnergyTwo EnergyFour "
              "EnergySix".split()]  # fmt: skip
OTHER_IDS += [f"Ant-{t}-v0" for t in "Energy0 EnergyPoint5 EnergyOne EnergyOnePoint5 EnergyTwo".split()]
OTHER_IDS += [f"Humanoid-{t}-v0" for t in "Energy0 EnergyOne EnergyPoint5 EnergyPoint1 EnergyPz5".split()]
OTHER_IDS += ["AntHeavy-Energy0-v0", "HalfCheetah-Energy0-v1"]


def test_every_working_reference_id_is_registered_and_no_broken_one() -> None:
    assert [i for i in OTHER_IDS if i not in ENV_SPECS] == []
    fch = {i for i in ENV_SPECS if i.startswith("FullCheetahHeavy-")}
    assert fch == {i for i in OTHER_IDS if i.startswith("FullCheetahHeavy-")}  # nothing the reference lacked
    broken = ("Giraffe", "Centripede", "Pusher2d", "PerfIndex", "Humanoidrllab", "MultiGoal", "Point2DEnv")
    assert not [i for i in ENV_SPECS if any(b in i for b in broken)]
    # registered without parameters: every energy weight 0, whatever the name says
    assert {ENV_SPECS[i].kwargs.get("energy_weight", 0.0) for i in OTHER_IDS} == {0.0}


def test_v00_ids_build_in_gymnasium_under_their_own_name() -> None:
    env = make("FullCheetahHeavy-Energy0-v00")
    assert env.unwrapped.ctrl_cost_weight == 0.0 and env.unwrapped.target_speed is None
    assert gym.make("motorsynergy/FullCheetahHeavy-Energy0_v00").unwrapped.ctrl_cost_weight == 0.0
    assert make("FullCheetahHeavy-Energy0-v0").unwrapped.ctrl_cost_weight == 0.1  # not overwritten
    assert make("FullCheetahHeavy-ExSpring-v410").unwrapped.ctrl_cost_weight == 1.0
    assert make("FullCheetahHeavy-MinSpring-v45").unwrapped.target_speed == 3.0


def _joint(m: mujoco.MjModel, name: str) -> tuple[list[float], float, float]:
    j = m.joint(name)
    return list(m.jnt_range[j.id]), float(m.dof_damping[j.dofadr[0]]), float(m.jnt_stiffness[j.id])


def test_real_fc_body_is_the_heavy_real_file() -> None:
    m = make("FullCheetahHeavy-RealFCG-v3").unwrapped.model
    assert float(m.body_mass.sum()) == pytest.approx(52.04 - 2.0, abs=1e-9)  # head 1 kg instead of 3
    assert float(m.body_mass[m.body("torso").id]) == pytest.approx(30 + 1 + 1 + 0.02 + 0.02)  # box head tail ears
    for side in "LR":  # the file's joint lines
        assert _joint(m, f"fthigh{side}")[1:] == (4.5, 200.0) and _joint(m, f"fshin{side}")[1:] == (3.0, 150.0)
        assert _joint(m, f"bthigh{side}")[1:] == (6.0, 240.0) and _joint(m, f"ffoot{side}")[1:] == (1.5, 60.0)
    np.testing.assert_array_equal(m.geom_friction[m.geom("floor").id], [3.0, 0.005, 0.0001])
    np.testing.assert_array_equal(m.geom_friction[m.geom("bfootL").id], [1.0, 0.005, 0.0001])
    np.testing.assert_array_equal(m.actuator_gear[:, 0], [85, 40, 20, 70, 40, 20] * 2)


def test_real_fc_tasks_weights_and_speed_scale() -> None:
    env = make("FullCheetahHeavy-RealFCT-v1")
    u = env.unwrapped
    assert (u.forward_reward_weight, u.ctrl_cost_weight, u.target_speed, u.task_info.gait) == (10.0, 0.0, 0.25,
                                                                                              "trot")  # fmt: skip
    env.reset(seed=0)
    info = env.step(np.full(12, 0.3))[4]
    assert info["reward_forward"] == pytest.approx(-10.0 * abs(info["forward_velocity"] - 0.25), rel=1e-12)
    assert info["reward_ctrl"] == 0.0
    speeds = [make(f"FullCheetahHeavy-RealFC-v{v}").unwrapped.target_speed for v in range(1, 7)]
    assert speeds == [0.25, 0.5, 0.75, 1.0, 1.25, 1.5]
    assert make("FullCheetahHeavy-RealFC-v2").unwrapped.forward_reward_weight == 5.0


def test_half_cheetah_v2_body_is_the_v2_file() -> None:
    m = make("HalfCheetah-Energy0-v1").unwrapped.model
    expected = {"bthigh": ([-1, 0.7], 6, 240), "bshin": ([-0.785, 0.785], 4.5, 120), "bfoot": ([-0.5, 0.5], 3, 60),
                "fthigh": ([-1, 0.7], 6, 240), "fshin": ([-0.785, 0.785], 4.5, 120), "ffoot": ([-0.5, 0.5], 3, 60)}
    for name, (rng, damping, stiffness) in expected.items():
        got = _joint(m, name)
        np.testing.assert_allclose(got[0], rng)
        assert got[1:] == (damping, stiffness), name
    np.testing.assert_array_equal(m.actuator_gear[:, 0], [120, 60, 30, 120, 60, 30])
    assert m.geom_size[m.geom("bthigh").id, 1] == 0.133 and float(m.body_mass.sum()) == pytest.approx(14.0)


def test_soft_gait_tasks_do_not_couple_and_pay_the_hand_penalty() -> None:
    env = make("FullCheetahHeavy-SymPenG-v6")  # weight 1, target 2.5, v* = 5
    env.reset(seed=0)
    assert env.unwrapped.task_info.gait is None and env.unwrapped.target_speed == 5.0
    raw = np.linspace(-0.9, 0.9, 12)
    info = env.step(raw)[4]
    np.testing.assert_array_equal(info["applied_action"], raw)
    assert info["reward_gait"] == pytest.approx(-abs(np.abs(raw[6:] - raw[:6]).sum() - 2.5), rel=1e-12)
    trot = make("FullCheetahHeavy-SymPenT-v0")  # weight 0.05, target 0
    trot.reset(seed=0)
    info = trot.step(raw)[4]
    assert info["reward_gait"] == pytest.approx(-0.05 * np.abs(raw[6:] + raw[:6]).sum(), rel=1e-12)
    # gallop2: one target per girdle (back T, front T2)
    a = np.zeros(12)
    a[6:9], a[9:12] = 0.2, -0.4
    assert soft_gait_residual(a, "gallop2", 0.5, 1.0) == pytest.approx(abs(0.6 - 0.5) + abs(1.2 - 1.0))
    g2 = make("FullCheetahHeavy", gait="gallop2", soft_gait_penalty_weight=2.0, soft_gait_target=0.5,
              soft_gait_target2=1.0)  # fmt: skip
    g2.reset(seed=0)
    assert g2.step(a)[4]["reward_gait"] == pytest.approx(-2.0 * 0.3)


def test_gc_tasks_skip_the_gallop_coupling_and_gfblr_has_none() -> None:
    for env_id in ("FullCheetahHeavy-SymlossGc-v4", "FullCheetahHeavy-SymlossGfblr-v0"):
        env = make(env_id)
        env.reset(seed=0)
        raw = np.linspace(-1, 1, 12)
        info = env.step(raw)[4]
        np.testing.assert_array_equal(info["applied_action"], raw)
        assert env.unwrapped.task_info.gait is None
        assert info["reward_contact"] == 0.0  # the reference's cfrc_ext was zero
    assert make("FullCheetahHeavy-SymlossGc-v4").unwrapped.contact_cost_weight == 8e-4


def test_gphase_tasks_copy_the_left_legs_of_15_steps_earlier() -> None:
    env = make("FullCheetahHeavy-MinSpringGphase-v4")
    env.reset(seed=0)
    lefts = [np.full(6, -1.0 + 0.05 * k) for k in range(20)]
    out = [env.step(np.concatenate([left, np.zeros(6)]))[4]["applied_action"] for left in lefts]
    for k in range(20):
        np.testing.assert_array_equal(out[k][6:], lefts[k - 15] if k >= 15 else lefts[k])


def test_symloss_t_v7_v8_couple_diagonally() -> None:
    for v, speed in ((7, 3.0), (8, 5.0)):
        env = make(f"FullCheetahHeavy-SymlossT-v{v}")
        env.reset(seed=0)
        raw = np.linspace(-1, 1, 12)
        a = env.step(raw)[4]["applied_action"]
        np.testing.assert_array_equal(a[9:12], raw[0:3])  # front right = back left
        np.testing.assert_array_equal(a[6:9], raw[3:6])  # back right = front left
        assert (env.unwrapped.task_info.gait, env.unwrapped.target_speed) == ("trotv2", speed)


def test_exspring_v21_runs_the_class_defaults_the_p1_full_cheetah() -> None:
    u = make("FullCheetahHeavy-ExSpring-v61").unwrapped
    assert float(u.model.body_mass.sum()) == pytest.approx(14.0) and u.target_speed is None and u.gait is None


# ------------------------------------------------------------------------------------------- gym-v3 walkers
def _capsule_mass(r: float, length: float, density: float = 1000.0) -> float:
    return density * (math.pi * r * r * length + 4.0 / 3.0 * math.pi * r**3)


def test_walker_body_equals_the_global_coordinate_file() -> None:
    m = make("Walker2d-Energy0-v0").unwrapped.model
    d = mujoco.MjData(m)
    mujoco.mj_kinematics(m, d)
    mujoco.mj_comPos(m, d)
    # joint anchors and geom centres at qpos0: the global numbers of gym's walker2d.xml
    for side in ("", "_left"):
        for joint, z in (("thigh", 1.05), ("leg", 0.6), ("foot", 0.1)):
            np.testing.assert_allclose(d.xanchor[m.joint(f"{joint}{side}_joint").id], [0, 0, z], atol=1e-12)
        for geom, centre in (("thigh", [0, 0, 0.825]), ("leg", [0, 0, 0.35]), ("foot", [0.1, 0, 0.1])):
            np.testing.assert_allclose(d.geom_xpos[m.geom(f"{geom}{side}_geom").id], centre, atol=1e-12)
    np.testing.assert_allclose(d.geom_xpos[m.geom("torso_geom").id], [0, 0, 1.25], atol=1e-12)
    masses = {"torso": _capsule_mass(0.05, 0.4), "thigh": _capsule_mass(0.05, 0.45),
              "leg": _capsule_mass(0.04, 0.5), "foot": _capsule_mass(0.06, 0.2)}  # fmt: skip
    for body, mass in masses.items():
        for side in ("", "_left") if body != "torso" else ("",):
            assert float(m.body_mass[m.body(body + side).id]) == pytest.approx(mass, rel=1e-9)
    assert [m.geom_friction[m.geom(g).id, 0] for g in ("foot_geom", "foot_left_geom")] == [0.9, 1.9]
    assert (m.nu, float(m.opt.timestep), m.actuator_gear[0, 0]) == (6, 0.002, 100.0)


def test_walker_matches_gymnasium_walker2d_v4_step_for_step() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # v4 is deprecated in favour of v5 (other feet friction)
        ref = gym.make("Walker2d-v4").unwrapped
    env = make("Walker2d-Energy0-v0")
    ref.reset(seed=1)
    env.reset(seed=1)
    u = env.unwrapped
    u.data.qpos[:], u.data.qvel[:] = ref.data.qpos, ref.data.qvel
    mujoco.mj_forward(u.model, u.data)
    rng = np.random.default_rng(0)
    for _ in range(400):
        a = rng.uniform(-1, 1, 6)
        obs_r, rew_r, term_r, _, _ = ref.step(a)
        obs, rew, term, _, info = env.step(a)
        np.testing.assert_array_equal(obs, obs_r)
        assert (rew, term) == (rew_r, term_r)
        if term:
            break
    assert term  # random actions fall within 400 steps
    assert info["reward_survive"] == 1.0 and info["ori_reward"] == rew


def test_locomotion_terminates_outside_the_healthy_range_and_clips_velocity() -> None:
    env = make("Walker2d-Energy0-v0")
    env.reset(seed=0)
    u = env.unwrapped
    u.data.qvel[:] = 50.0
    obs, _, term, _, _ = env.step(np.zeros(6))
    assert np.all(np.abs(obs[8:]) <= 10.0) and np.any(obs[8:] == 10.0)
    env.reset(seed=0)
    u.data.qpos[2] = 1.2  # pitch beyond (-1, 1)
    assert env.step(np.zeros(6))[2]
    ant = make("Ant-Energy0-v0")
    ant.reset(seed=0)
    ant.unwrapped.data.qpos[2] = 1.3  # torso above the healthy band (0.2, 1.0)
    assert ant.step(np.zeros(8))[2]
    ant.reset(seed=0)
    obs, _, term, _, info = ant.step(np.zeros(8))
    assert not term and obs.shape == (111,) and np.all(obs[27:] == 0.0)
    assert info["reward_survive"] == 1.0 and info["reward_forward"] == info["forward_velocity"]


def test_ant_bodies_against_gymnasium_ant_and_total_mass() -> None:
    stock = gym.make("Ant-v5").unwrapped.model
    ant = make("Ant-Energy0-v0").unwrapped
    np.testing.assert_allclose(ant.model.body_mass, stock.body_mass, rtol=1e-12)
    assert ant.joint_names == ("hip_4", "ankle_4", "hip_1", "ankle_1", "hip_2", "ankle_2", "hip_3", "ankle_3")
    heavy = make("AntHeavy-Energy0-v0").unwrapped.model
    assert float(heavy.body_mass.sum()) == pytest.approx(30.0)
    np.testing.assert_allclose(heavy.body_mass / heavy.body_mass.sum(), stock.body_mass / stock.body_mass.sum())


def test_humanoid_body_and_mass_centre_velocity() -> None:
    env = make("Humanoid-EnergyPz5-v0")
    u = env.unwrapped
    m = u.model
    file_gears = {"abdomen_z": 100, "abdomen_y": 100, "right_hip_y": 300, "left_knee": 200, "left_elbow": 25}
    for name, gear in file_gears.items():
        assert m.actuator_gear[u.joint_names.index(name), 0] == pytest.approx(0.4 * gear)
    assert u.joint_names[:2] == ("abdomen_z", "abdomen_y") and m.nu == 17
    np.testing.assert_allclose(np.degrees(m.jnt_range[m.joint("left_hip_y").id]), [-120, 20])
    np.testing.assert_array_equal(m.actuator_ctrlrange, np.tile([-1.0, 1.0], (17, 1)))
    env.reset(seed=0)
    com = lambda: float((m.body_mass * u.data.xipos[:, 0]).sum() / m.body_mass.sum())  # noqa: E731
    before = com()
    a = np.linspace(-0.5, 0.5, 17)
    obs, reward, _, _, info = env.step(a)
    mujoco.mj_kinematics(m, u.data)
    v = (com() - before) / u.dt
    assert obs.shape == (376,) and u.dt == pytest.approx(0.015)
    assert info["forward_velocity"] == pytest.approx(v, rel=1e-12)
    assert info["reward_forward"] == pytest.approx(0.25 * v, rel=1e-12)
    assert info["reward_ctrl"] == pytest.approx(-0.1 * float(((0.4 * a) ** 2).sum()), rel=1e-12)
    assert info["reward_survive"] == 5.0 and reward == pytest.approx(info["ori_reward"])
