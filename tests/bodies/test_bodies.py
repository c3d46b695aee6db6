"""Compiled bodies against the specification tables (docs/reference.md, 'Cheetah bodies' to
'FullCheetahHeavy and gaits')."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from motorsynergy import MotorsynergyError
from motorsynergy.bodies import body_parameters, build, compile_body
from motorsynergy.tasks import make

HC_GEAR = [120, 90, 60, 120, 60, 30]
HC_DAMPING = [6, 4.5, 3, 4.5, 3, 1.5]
HC_STIFFNESS = [240, 180, 120, 180, 120, 60]


def _masses(model: mujoco.MjModel) -> dict[str, float]:
    return {model.body(i).name: float(model.body_mass[i]) for i in range(1, model.nbody)}


def _actuated(model: mujoco.MjModel, field: str) -> np.ndarray:
    dofs = model.jnt_dofadr[model.actuator_trnid[:, 0]]
    if field == "stiffness":
        return model.jnt_stiffness[model.actuator_trnid[:, 0]]
    return getattr(model, f"dof_{field}")[dofs]


@pytest.mark.parametrize(
    ("env_id", "masses"),
    [
        (
            "HalfCheetah-Energy0-v0",
            dict(
                torso=6.2502, bthigh=1.5435, bshin=1.5874, bfoot=1.0954, fthigh=1.4381, fshin=1.2008, ffoot=0.8845
            ),
        ),
        (
            "HalfCheetahHeavy-Energy0-v0",
            dict(
                torso=12.5004, bthigh=3.0870, bshin=3.1749, bfoot=2.1908, fthigh=2.8762, fshin=2.4017, ffoot=1.7690
            ),
        ),
        (
            "HalfCheetah4dof-Energy0-v0",
            dict(torso=6.4807, bthigh=1.6004, bshin=1.6460, bfoot=1.1358, fthigh=1.4911, fshin=1.6460),
        ),
        (
            "HalfCheetah2dof-Energy0-v0",
            dict(torso=6.4807, bthigh=1.6004, bshin=1.6460, bfoot=1.1358, fthigh=1.4911, fshin=1.6460),
        ),
    ],
)
def test_half_cheetah_masses(env_id, masses):
    model = make(env_id).unwrapped.model
    got = _masses(model)
    for name, mass in masses.items():
        assert got[name] == pytest.approx(mass, abs=1e-3), name
    assert set(got) == set(masses)
    assert model.opt.timestep == 0.01 and model.opt.integrator == mujoco.mjtIntegrator.mjINT_EULER


def test_half_cheetah_joints_and_subsets():
    model = make("HalfCheetah-Energy0-v0").unwrapped.model
    np.testing.assert_array_equal(model.actuator_gear[:, 0], HC_GEAR)
    np.testing.assert_array_equal(_actuated(model, "damping"), HC_DAMPING)
    np.testing.assert_array_equal(_actuated(model, "stiffness"), HC_STIFFNESS)
    np.testing.assert_array_equal(_actuated(model, "armature"), [0.1] * 6)
    np.testing.assert_allclose(model.jnt_range[3], [-0.52, 1.05])
    info = make("HalfCheetah4dof-Energy0-v0").unwrapped.task_info
    assert info.joint_names == ("bthigh", "bshin", "fthigh", "fshin")
    m4 = make("HalfCheetah4dof-Energy0-v0").unwrapped.model
    np.testing.assert_array_equal(m4.actuator_gear[:, 0], [120, 90, 120, 60])
    np.testing.assert_allclose(m4.geom("fshin").size[1], 0.15)  # the 4dof model's lengthened front shin
    squat2 = make("HalfCheetahSquat2dof-EnergyAlt-v0").unwrapped
    assert squat2.task_info.joint_names == ("bshin", "fshin")
    assert _masses(squat2.model)["ffoot"] == pytest.approx(0.8845, abs=1e-3)  # stock geometry kept


def test_full_cheetah_p1():
    env = make("FullCheetah-Energy0-v0").unwrapped
    m = env.model
    got = _masses(m)
    assert got["torso"] == pytest.approx(10.1759, abs=1e-3)
    for side in "LR":
        for name, mass in dict(
            bthigh=0.3808, bshin=0.3917, bfoot=0.2703, fthigh=0.3548, fshin=0.2963, ffoot=0.2182
        ).items():
            assert got[name + side] == pytest.approx(mass, abs=1e-3)
    assert (m.nq, m.nv, m.nu) == (15, 15, 12)
    np.testing.assert_array_equal(m.actuator_gear[:, 0], HC_GEAR * 2)
    np.testing.assert_allclose(m.body("fthighL").pos, [0.45, 0.1, 0.0])
    np.testing.assert_allclose(m.body("bthighR").pos, [-0.5, -0.1, 0.0])
    assert env.task_info.joint_names[:6] == ("bthighL", "bshinL", "bfootL", "fthighL", "fshinL", "ffootL")


@pytest.mark.parametrize(
    ("env_id", "damping"),
    [
        ("FullCheetahHeavy-SymlossG-v4", [6, 4.5, 3, 4.5, 3, 1.5]),
        ("FullCheetahHeavy-MinSpringG-v4", [7.5, 6, 4.5, 6, 4.5, 3]),
        ("FullCheetahHeavy-ExSpringG-v4", [4.5, 3, 1.5, 3.5, 2, 0.5]),
    ],
)
def test_full_cheetah_heavy(env_id, damping):
    m = make(env_id).unwrapped.model
    assert float(m.body_mass.sum()) == pytest.approx(52.04, abs=1e-3)
    got = _masses(m)
    assert got["torso"] == pytest.approx(34.04, abs=1e-3)
    assert [got[n + "L"] for n in ("bthigh", "bshin", "bfoot", "fthigh", "fshin", "ffoot")] == pytest.approx(
        [3, 1, 0.5, 3, 1, 0.5], abs=1e-3
    )
    np.testing.assert_array_equal(m.actuator_gear[:, 0], [85, 40, 20, 70, 40, 20] * 2)
    np.testing.assert_array_equal(_actuated(m, "damping"), damping * 2)
    np.testing.assert_array_equal(_actuated(m, "stiffness"), HC_STIFFNESS * 2)
    assert m.geom_friction[m.geom("floor").id, 0] == 0.8


@pytest.mark.parametrize(
    ("n", "segments"),
    [
        (2, [2.0, 1.0]),
        (4, [1.0, 1.0, 0.5, 0.5]),
        (6, [1.0, 1.0, 0.25, 0.25, 0.25, 0.25]),
        (8, [0.5] * 4 + [0.25] * 4),
    ],
)
def test_vertical_arm(n, segments):
    env = make("VA-Energy0-v0" if n == 2 else f"VA{n}dof-Energy0-v0").unwrapped
    m = env.model
    masses = [m.body_mass[m.body(j).id] for j in env.task_info.joint_names]
    assert masses == pytest.approx(segments, abs=1e-6)
    assert m.body_mass[m.body("fingertip").id] == pytest.approx(0.33)
    assert float(m.body_mass.sum()) == pytest.approx(3.33, abs=1e-3)
    shoulder = np.array([name.startswith("shoulder") for name in env.task_info.joint_names])
    np.testing.assert_array_equal(m.actuator_gear[:, 0], np.where(shoulder, 30, 25))
    np.testing.assert_array_equal(_actuated(m, "damping"), np.where(shoulder, 1, 0))
    np.testing.assert_array_equal(_actuated(m, "armature"), [1.0] * n)
    np.testing.assert_allclose(m.jnt_range, np.where(shoulder[:, None], [-2, 0.5], [-2, 0]))
    assert m.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4 and env.dt == pytest.approx(0.02)
    tip = m.body("fingertip").id
    data = mujoco.MjData(m)
    mujoco.mj_kinematics(m, data)
    reach = np.linalg.norm(data.xpos[tip] - m.body(env.task_info.joint_names[0]).pos)
    assert reach == pytest.approx(0.22 if n == 2 else 0.21, abs=1e-9)
    big = make("VA4dof-bigRange-v0").unwrapped.model
    np.testing.assert_allclose(big.jnt_range, [[-2.3, 1], [-2.3, 1], [-2.5, 0], [-2.5, 0]])


@pytest.mark.parametrize(
    ("env_id", "joints", "gear", "limb"),
    [
        ("RealArm3dof-Energy0-v0", ["s_flexion", "s_rotation", "e_flexion"], 100, 1.0),
        ("RealArm5dof-Energy0-v0", ["s_abduction", "s_flexion", "s_rotation", "e_flexion", "w_flexion"], 100, 1.0),
        ("RealArm7dof-Energy0-v0", None, 100, 1.0),
        ("RealArm7dof-Energy0-v4", None, 50, 1.0),
        ("RealArm7dof-Energy0-v5", None, 25, 1.0),
        ("RealArm7dof-Energy0-v6", None, 25, 2.0),
    ],
)
def test_real_arm(env_id, joints, gear, limb):
    env = make(env_id).unwrapped
    m = env.model
    all7 = ["s_abduction", "s_flexion", "s_rotation", "e_flexion", "e_pronation", "w_abduction", "w_flexion"]
    assert list(env.task_info.joint_names) == (joints or all7)
    np.testing.assert_array_equal(m.actuator_gear[:, 0], [gear] * m.nu)
    got = _masses(m)
    assert [got["upperarm"], got["forearm"], got["palm"]] == pytest.approx(
        [1.978 * limb, 1.183 * limb, 0.445 * limb], abs=1e-3
    )
    assert got["finger"] == pytest.approx(0.0783, abs=1e-3) and got["fingertip"] == pytest.approx(0.0141, abs=1e-3)
    expected_damping = [1.0 if j.startswith("w_") else 5.0 for j in env.task_info.joint_names]
    np.testing.assert_array_equal(_actuated(m, "damping"), expected_damping)
    assert m.opt.iterations == 20 and m.opt.gravity[2] == -9.8 and env.dt == pytest.approx(0.02)
    if limb == 1.0:
        assert float(m.body_mass.sum()) == pytest.approx(3.6985, abs=1e-3)


def test_real_arm_reach_matches_spec():
    m = compile_body(build("real_arm", n_joints=7))
    data = mujoco.MjData(m)
    data.qpos[m.joint("e_flexion").qposadr[0]] = -1.5  # lower limit: the straightest the arm gets
    mujoco.mj_kinematics(m, data)
    reach = np.linalg.norm(data.xpos[m.body("fingertip").id] - m.body("upperarm").pos)
    assert reach == pytest.approx(0.6996, abs=1e-4)


@pytest.mark.parametrize("redundant", [False, True])
def test_long_ant(redundant):
    env = make("AntSquaTRedundant-Energy0-v0" if redundant else "AntRun-Energy0-v0").unwrapped
    m = env.model
    assert env.task_info.joint_names == (
        "hip_1",
        "ankle_1",
        "hip_2",
        "ankle_2",
        "hip_3",
        "ankle_3",
        "hip_4",
        "ankle_4",
    )
    np.testing.assert_array_equal(m.actuator_gear[:, 0], [80, 100] * 4)
    assert float(m.body_mass.sum()) == pytest.approx(3.868, abs=1e-3)
    assert m.body_mass[m.body("torso").id] == pytest.approx(3.0)
    assert sorted(np.round(m.body_mass[2:14], 4)) == sorted([0.0392, 0.0392, 0.1387] * 4)
    assert m.body("torso").pos[2] == pytest.approx(1.4)
    assert m.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4 and env.dt == pytest.approx(0.05)
    np.testing.assert_array_equal(_actuated(m, "damping"), [1.0] * 8)
    deg = np.degrees(m.jnt_range[m.actuator_trnid[:, 0]])
    np.testing.assert_allclose(deg[1::2], [[10, 50], [-50, -10], [-50, -10], [10, 50]])
    if redundant:
        np.testing.assert_allclose(deg[0::2], [[0, 30], [-30, 0], [-30, 0], [0, 30]])
        hips, ankles = m.actuator_trnid[0::2, 0], m.actuator_trnid[1::2, 0]
        np.testing.assert_allclose(m.jnt_axis[hips], m.jnt_axis[ankles])
    else:
        np.testing.assert_allclose(deg[0::2], [[-20, 20]] * 4)


def test_common_edits_and_mass_scale():
    base = compile_body(build("half_cheetah"))
    heavy = compile_body(build("half_cheetah", mass_scale=2.0, joints=["bthigh", "fthigh"], gear=50.0))
    np.testing.assert_allclose(heavy.body_mass, 2 * base.body_mass)
    np.testing.assert_allclose(heavy.body_inertia, 2 * base.body_inertia)
    assert heavy.nu == 2 and list(heavy.actuator_gear[:, 0]) == [50.0, 50.0]
    assert heavy.njnt == 5  # rootx, rootz, rooty + the two kept joints
    with pytest.raises(MotorsynergyError, match="joints must be distinct actuated joints"):
        build("half_cheetah", joints=["knee"])
    with pytest.raises(MotorsynergyError, match="closest"):
        build("half_cheetah", mas_scale=2.0)
    assert "heavy" in body_parameters("full_cheetah") and "joints" in body_parameters("full_cheetah")


def test_user_xml_that_does_not_compile_names_file_and_mujoco_message(tmp_path):
    bad = tmp_path / "robot.xml"
    bad.write_text(
        '<mujoco><worldbody><body><joint name="a"/><geom size=".1"/></body></worldbody>'
        '<actuator><motor joint="knee"/></actuator></mujoco>'
    )
    with pytest.raises(MotorsynergyError) as exc:
        build("xml", path=bad)
    assert str(bad) in str(exc.value) and "knee" in str(exc.value) and "compile" in str(exc.value)
    broken = tmp_path / "broken.xml"
    broken.write_text("<mujoco><worldbody></mujoco>")
    with pytest.raises(MotorsynergyError, match=r"broken\.xml.*parse"):
        build("xml", path=broken)
