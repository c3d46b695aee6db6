"""The planar Walker2d and the Humanoid of the reference's unused ids (docs/reference.md, 'Other reference ids').

Both start from Gymnasium's shipped model files, edited with ``mujoco.MjSpec``:

* ``walker2d``: the reference file is gym's ``walker2d.xml``, written in *global* coordinates, which MuJoCo
  after 2.3.3 no longer accepts. Gymnasium's ``walker2d.xml`` is that model converted to local coordinates
  (feet friction 0.9 / 1.9 kept); ``tests/bodies/test_bodies.py`` checks the compiled joint anchors and
  geoms against the global numbers of the original file.
* ``humanoid``: Gymnasium's ``humanoid.xml`` with the reference's two differences (actuator order abdomen_z,
  abdomen_y; left hip_y range [-120°, 20°]). Its motors have control range ±0.4, which the reference's action
  wrapper reached by scaling the policy's [-1, 1]; here the range is [-1, 1] and every gear is 0.4× the file's,
  so a policy action gives the same torque.
"""

from __future__ import annotations

import mujoco

from motorsynergy.bodies._spec import gymnasium_asset, load_xml, replace_motors

__all__ = ["HUMANOID_JOINTS", "WALKER_JOINTS", "humanoid", "walker2d"]

#: Actuated joints of the Walker2d, in actuator order (right leg, then left leg).
WALKER_JOINTS = ("thigh_joint", "leg_joint", "foot_joint", "thigh_left_joint", "leg_left_joint", "foot_left_joint")
#: Actuated joints of the reference Humanoid, in its actuator order.
HUMANOID_JOINTS = ("abdomen_z", "abdomen_y", "abdomen_x", "right_hip_x", "right_hip_z", "right_hip_y",
                   "right_knee", "left_hip_x", "left_hip_z", "left_hip_y", "left_knee", "right_shoulder1",
                   "right_shoulder2", "right_elbow", "left_shoulder1", "left_shoulder2", "left_elbow")  # fmt: skip
#: The humanoid file's motor control range is ±0.4 (the reference's action wrapper scaled [-1, 1] onto it).
HUMANOID_CTRL_SCALE = 0.4
_HUMANOID_LEFT_HIP_Y_RANGE = (-120.0, 20.0)  # degrees; Gymnasium's file has -110


def walker2d() -> mujoco.MjSpec:
    """The planar biped of gym's Walker2d (docs/reference.md, 'Other reference ids').

    Returns
    -------
    mujoco.MjSpec
        Planar root (rootx, rootz with ref 1.25, rooty), nq = nv = 9, six motors of gear 100
        (:data:`WALKER_JOINTS`); timestep 0.002, RK4; capsules of density 1000 (23.68 kg in all).
    """
    return load_xml(gymnasium_asset("walker2d.xml"))


def humanoid() -> mujoco.MjSpec:
    """The 17-motor Humanoid of gym's Humanoid-v3, as the reference's file (module docstring).

    Returns
    -------
    mujoco.MjSpec
        Free root, nq = 24, nv = 23, nu = 17 (:data:`HUMANOID_JOINTS`), control range [-1, 1] with gears 0.4× the
        file's (40 … 120 N·m); timestep 0.003, RK4, PGS solver.
    """
    spec = load_xml(gymnasium_asset("humanoid.xml"))
    spec.joint("left_hip_y").range = list(_HUMANOID_LEFT_HIP_Y_RANGE)
    gears = {act.target: float(act.gear[0]) for act in spec.actuators}
    replace_motors(spec, {name: HUMANOID_CTRL_SCALE * gears[name] for name in HUMANOID_JOINTS})
    return spec
