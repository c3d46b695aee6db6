"""Arms built from the numbers of the specification: the 2-D vertical arm and the 3-D arm.

Neither reference family derives from a Gymnasium model, so both are assembled here
with ``mujoco.MjSpec`` from the tables of the specification (docs/reference.md, 'Vertical arm',
'3-D arm'). No contacts are possible in either model (every geom has
contype = conaffinity = 0, and there is no floor), as in the reference runs.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import mujoco

from motorsynergy.bodies._spec import add_motor
from motorsynergy.errors import MotorsynergyError

__all__ = ["REAL_ARM_JOINTS", "VERTICAL_ARM_LAYOUTS", "real_arm", "vertical_arm"]

# ----------------------------------------------------------------------------------------------- vertical arm
# (joint name, segment length [m], segment mass [kg], capsule length [m]) from the shoulder down
# (docs/reference.md, 'Vertical arm').
VERTICAL_ARM_LAYOUTS: dict[int, tuple[tuple[str, float, float, float], ...]] = {
    2: (("shoulder", 0.11, 2.0, 0.11), ("elbow", 0.11, 1.0, 0.10)),
    4: (("shoulder", 0.055, 1.0, 0.055), ("shoulder2", 0.055, 1.0, 0.055),
        ("elbow", 0.05, 0.5, 0.05), ("elbow2", 0.05, 0.5, 0.05)),
    6: (("shoulder", 0.055, 1.0, 0.055), ("shoulder2", 0.055, 1.0, 0.055),
        *((f"elbow{s}", 0.025, 0.25, 0.025) for s in ("", "2", "3", "4"))),
    8: tuple((f"shoulder{s}", 0.0275, 0.5, 0.0275) for s in ("", "2", "3", "4"))
    + tuple((f"elbow{s}", 0.025, 0.25, 0.025) for s in ("", "2", "3", "4")),
}  # fmt: skip
_VA_SHOULDER_POS = (0.0, 0.01, -0.005)
_VA_RADIUS = 0.01
_VA_TIP_MASS = 0.33
# "shoulder"-type and "elbow"-type joints (docs/reference.md, 'Vertical arm').
_VA_JOINT = {"shoulder": {"range": (-2.0, 0.5), "damping": 1.0, "gear": 30.0},
             "elbow": {"range": (-2.0, 0.0), "damping": 0.0, "gear": 25.0}}  # fmt: skip
_VA_ARMATURE = 1.0
# Range variants (ids VA*-smallRange / -bigRange, docs/reference.md, 'Vertical arm'), per model: joint -> range.
_SMALL = {
    2: {"shoulder": (-0.5, 0.0), "elbow": (-1.5, 0.0)},
    4: {"shoulder": (-1.0, 0.0), "shoulder2": (-0.5, 0.0), "elbow": (-1.0, 0.0), "elbow2": (-0.5, 0.0)},
    6: {"shoulder": (-0.5, 0.0), "shoulder2": (-0.5, 0.0), "elbow": (-1.0, 0.0),
        "elbow2": (-0.5, 0.0), "elbow3": (-0.5, 0.0), "elbow4": (-0.5, 0.0)},
    8: {name: (-0.5, 0.0) for name, *_ in VERTICAL_ARM_LAYOUTS[8]},
}  # fmt: skip
_BIG = {"shoulder": (-2.3, 1.0), "elbow": (-2.5, 0.0)}


def _kind(name: str) -> str:
    return "shoulder" if name.startswith("shoulder") else "elbow"


def _add_light_and_target(spec: mujoco.MjSpec, target_pos: Sequence[float], camera: dict) -> None:
    spec.worldbody.add_light(pos=[0, -1, 2], dir=[0, 1, -1], diffuse=[0.9, 0.9, 0.9])
    spec.worldbody.add_camera(name="side", **camera)
    body = spec.worldbody.add_body(name="target", pos=list(target_pos), mocap=True)
    body.add_site(name="target", size=[0.015, 0, 0], rgba=[0.9, 0.2, 0.2, 1])


def _arm_spec(modelname: str, *, integrator: mujoco.mjtIntegrator, gravity: Sequence[float], armature: float,
              iterations: int | None = None) -> mujoco.MjSpec:
    """An empty arm model: radians, inertia from the geoms, timestep 0.01, no contacts, this joint armature."""
    spec = mujoco.MjSpec()
    spec.modelname = modelname
    spec.compiler.degree = False  # every angle here is in radians
    spec.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_AUTO
    spec.option.timestep = 0.01
    spec.option.integrator = integrator
    if iterations is not None:
        spec.option.iterations = iterations
    spec.option.gravity = list(gravity)
    spec.default.joint.armature = armature
    spec.default.geom.contype = 0
    spec.default.geom.conaffinity = 0
    return spec


def _va_ranges(n_joints: int, ranges: str | Mapping[str, Sequence[float]]) -> dict[str, Sequence[float]]:
    """Joint -> (low, high) of the vertical arm: a preset ("default", "small", "big") or the defaults updated by
    a mapping."""
    layout = VERTICAL_ARM_LAYOUTS[n_joints]
    default = {name: _VA_JOINT[_kind(name)]["range"] for name, *_ in layout}
    if not isinstance(ranges, str):
        return default | dict(ranges)
    if ranges == "default":
        return default
    if ranges == "small":
        return _SMALL[n_joints]
    if ranges == "big":
        return {name: _BIG[_kind(name)] for name, *_ in layout}
    raise MotorsynergyError(
        f"unknown ranges preset {ranges!r}",
        where="ranges",
        fix="use 'default', 'small', 'big' or a mapping",
    )


def vertical_arm(*, n_joints: int = 2, ranges: str | Mapping[str, Sequence[float]] = "default") -> mujoco.MjSpec:
    """The 2-D vertical arm of Paper 2 (reference ``vertical_arm*.xml``, docs/reference.md, 'Vertical arm').

    A chain hanging from the shoulder at (0, 0.01, -0.005) along -z; every hinge axis
    is +y, so it moves in the x–z plane against gravity. Capsules of radius 0.01 with
    explicit masses, and a fingertip sphere (r 0.01, 0.33 kg): total 3.33 kg, reach
    0.22 m (2 joints) or 0.21 m. Timestep 0.01, RK4, joint armature 1, motors ±1.

    Parameters
    ----------
    n_joints : {2, 4, 6, 8}, default=2
        Layout of :data:`VERTICAL_ARM_LAYOUTS`.
    ranges : {"default", "small", "big"} or mapping joint -> (low, high), default="default"
        "default": shoulder-type joints [-2, 0.5], elbow-type [-2, 0]; "small"/"big" are
        the ``smallRange``/``bigRange`` variants of docs/reference.md, 'Vertical arm'.

    Returns
    -------
    mujoco.MjSpec
        Shoulder-type joints: damping 1, gear 30; elbow-type: damping 0, gear 25.
    """
    if n_joints not in VERTICAL_ARM_LAYOUTS:
        raise MotorsynergyError(
            f"the vertical arm has 2, 4, 6 or 8 joints, got n_joints={n_joints}", where="n_joints"
        )
    layout = VERTICAL_ARM_LAYOUTS[n_joints]
    table = _va_ranges(n_joints, ranges)
    spec = _arm_spec(f"vertical_arm_{n_joints}dof", integrator=mujoco.mjtIntegrator.mjINT_RK4,
                     gravity=(0, 0, -9.81), armature=_VA_ARMATURE)
    parent, pos = spec.worldbody, list(_VA_SHOULDER_POS)
    for name, length, mass, capsule in layout:
        body = parent.add_body(name=name, pos=pos)
        kind = _VA_JOINT[_kind(name)]
        body.add_joint(
            name=name,
            type=mujoco.mjtJoint.mjJNT_HINGE,
            axis=[0, 1, 0],
            range=list(table[name]),
            damping=[kind["damping"], 0, 0],
            limited=mujoco.mjtLimited.mjLIMITED_TRUE,
        )
        body.add_geom(
            name=name,
            type=mujoco.mjtGeom.mjGEOM_CAPSULE,
            fromto=[0, 0, 0, 0, 0, -capsule],
            size=[_VA_RADIUS, 0, 0],
            mass=mass,
            rgba=[0.4, 0.6, 0.8, 1],
        )
        parent, pos = body, [0.0, 0.0, -length]
    tip = parent.add_body(name="fingertip", pos=pos)
    tip.add_geom(name="fingertip", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[_VA_RADIUS, 0, 0], mass=_VA_TIP_MASS)
    for name, *_ in layout:
        spec.add_actuator(
            name=name,
            target=name,
            trntype=mujoco.mjtTrn.mjTRN_JOINT,
            gear=[_VA_JOINT[_kind(name)]["gear"], 0, 0, 0, 0, 0],
            ctrlrange=[-1, 1],
            ctrllimited=mujoco.mjtLimited.mjLIMITED_TRUE,
        )
    _add_light_and_target(spec, (0.15, 0.01, -0.1), {"pos": [0.1, -0.8, -0.1], "xyaxes": [1, 0, 0, 0, 0, 1]})
    return spec


# -------------------------------------------------------------------------------------------------- 3-D arm
# (name, axis, range, damping) in qpos order (docs/reference.md, '3-D arm'); "arm" class damping 5, wrist 1.
REAL_ARM_JOINTS: tuple[tuple[str, tuple[float, float, float], tuple[float, float], float], ...] = (
    ("s_abduction", (1, 0, 0), (-1.57, 0.7), 5.0),
    ("s_flexion", (0, -1, 0), (-0.85, 1.57), 5.0),
    ("s_rotation", (0, 0, 1), (-0.85, 0.85), 5.0),
    ("e_flexion", (0, -1, 0), (-1.5, 1.05), 5.0),
    ("e_pronation", (-1, 0, 0), (-1.5, 1.57), 5.0),
    ("w_abduction", (0, 0, 1), (-0.5, 0.5), 1.0),
    ("w_flexion", (0, -1, 0), (-1.05, 1.05), 1.0),
)
_REAL_ARM_KEPT = {
    3: ("s_flexion", "s_rotation", "e_flexion"),
    4: ("s_abduction", "s_flexion", "s_rotation", "e_flexion"),
    5: ("s_abduction", "s_flexion", "s_rotation", "e_flexion", "w_flexion"),
    6: ("s_abduction", "s_flexion", "s_rotation", "e_flexion", "w_abduction", "w_flexion"),
    7: tuple(j[0] for j in REAL_ARM_JOINTS),
}
_REAL_ARM_ARMATURE = 0.1
_REAL_ARM_SEGMENTS = {"upperarm": 1.978, "forearm": 1.183, "palm": 0.445}  # kg (docs/reference.md, '3-D arm')
_REAL_ARM_FINGER_MASS = 0.0783  # the 12 finger capsules of the reference, lumped into four


def _add_kept_joints(body: mujoco.MjsBody, names: Sequence[str]) -> None:
    """The hinges ``names`` of :data:`REAL_ARM_JOINTS` on ``body``, with their axes, ranges and damping."""
    joints = {j[0]: j for j in REAL_ARM_JOINTS}
    for name in names:
        _, axis, rng, damping = joints[name]
        body.add_joint(
            name=name,
            type=mujoco.mjtJoint.mjJNT_HINGE,
            axis=list(axis),
            range=list(rng),
            damping=[damping, 0, 0],
            limited=mujoco.mjtLimited.mjLIMITED_TRUE,
        )


def real_arm(*, n_joints: int = 7, gear: float = 100.0, limb_mass_scale: float = 1.0) -> mujoco.MjSpec:
    """The 3-D human-like arm of Paper 2 (reference ``real_arm{3..7}dof.xml``, docs/reference.md, '3-D arm').

    Upper arm at (-0.15, 0, 0.6) (capsule r 0.05, 0.345 m, 1.978 kg), forearm 0.36 m
    below (capsule r 0.035 along +x, 0.225 m, 1.183 kg), palm 0.27 m along the forearm
    (box, 0.445 kg), fingers 0.09 m further (0.0783 kg) and the fingertip body 0.07 m
    from the palm (sphere r 0.015, 0.0141 kg). Total 3.6985 kg; reach 0.6996 m.
    Timestep 0.01, Euler, 20 solver iterations, gravity -9.8, armature 0.1.

    Parameters
    ----------
    n_joints : {3, 4, 5, 6, 7}, default=7
        Joints kept (docs/reference.md, '3-D arm'); the others are welded at 0, geometry and masses unchanged.
    gear : float, default=100.0
        Gear of every motor (50: ``real_arm7dofLessTorque``, 25: ``MinTorque``, 60: the "LT" files).
    limb_mass_scale : float, default=1.0
        Factor on the upper-arm, forearm and palm masses (2, 1.5, 2.5: the ``MoreWeight``,
        ``1p5Weight``, ``2p5Weight`` files); the fingers are unchanged.

    Returns
    -------
    mujoco.MjSpec
        Joints and actuators in the docs/reference.md, '3-D arm' order restricted to the kept joints.
    """
    if n_joints not in _REAL_ARM_KEPT:
        raise MotorsynergyError(f"the 3-D arm has 3 to 7 joints, got n_joints={n_joints}", where="n_joints")
    if not (limb_mass_scale > 0 and math.isfinite(limb_mass_scale)):
        raise MotorsynergyError(
            f"limb_mass_scale must be positive, got {limb_mass_scale}", where="limb_mass_scale"
        )
    kept = _REAL_ARM_KEPT[n_joints]
    spec = _arm_spec(f"real_arm_{n_joints}dof", integrator=mujoco.mjtIntegrator.mjINT_EULER, gravity=(0, 0, -9.8),
                     armature=_REAL_ARM_ARMATURE, iterations=20)

    def add_joints(body: mujoco.MjsBody, names: Sequence[str]) -> None:
        _add_kept_joints(body, [name for name in names if name in kept])

    capsule, skin = mujoco.mjtGeom.mjGEOM_CAPSULE, [0.85, 0.7, 0.6, 1]
    upper = spec.worldbody.add_body(name="upperarm", pos=[-0.15, 0, 0.6])
    add_joints(upper, ("s_abduction", "s_flexion", "s_rotation"))
    upper.add_geom(name="upperarm", type=capsule, fromto=[0, 0, 0, 0, 0, -0.345], size=[0.05, 0, 0],
                   mass=_REAL_ARM_SEGMENTS["upperarm"] * limb_mass_scale, rgba=skin)  # fmt: skip
    fore = upper.add_body(name="forearm", pos=[0, 0, -0.36])
    add_joints(fore, ("e_flexion", "e_pronation"))
    fore.add_geom(name="forearm", type=capsule, fromto=[0, 0, 0, 0.225, 0, 0], size=[0.035, 0, 0],
                  mass=_REAL_ARM_SEGMENTS["forearm"] * limb_mass_scale, rgba=skin)  # fmt: skip
    palm = fore.add_body(name="palm", pos=[0.27, 0, 0])
    add_joints(palm, ("w_abduction", "w_flexion"))
    palm.add_geom(name="palm", type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.045, 0.04, 0.01], pos=[0.045, 0, 0],
                  mass=_REAL_ARM_SEGMENTS["palm"] * limb_mass_scale, rgba=skin)  # fmt: skip
    finger = palm.add_body(name="finger", pos=[0.09, 0, 0])
    for k, y in enumerate((-0.03, -0.01, 0.01, 0.03)):
        finger.add_geom(name=f"finger{k}", type=capsule, fromto=[0, y, 0, 0.04, y, 0], size=[0.008, 0, 0],
                        mass=_REAL_ARM_FINGER_MASS / 4, rgba=skin)  # fmt: skip
    tip = finger.add_body(name="fingertip", pos=[-0.02, 0, 0])
    tip.add_geom(name="fingertip", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.015, 0, 0], pos=[-0.02, 0, 0],
                 rgba=[0.9, 0.9, 0.9, 1])  # fmt: skip
    for name in kept:
        add_motor(spec, name, gear)
    _add_light_and_target(spec, (0.25, 0.01, 0.3), {"pos": [0.3, -2.0, 0.4], "xyaxes": [1, 0, 0, 0, 0, 1]})
    return spec
