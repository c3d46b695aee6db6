"""Planar cheetahs: the HalfCheetah chain and the 12-joint FullCheetah quadruped.

Both start from Gymnasium's shipped ``half_cheetah.xml`` (the reference
``half_cheetah.xml`` is byte-identical to it, docs/reference.md, 'Cheetah bodies'); every other model of the
two families is an edit of that file made here with ``mujoco.MjSpec``:

* HalfCheetah, Heavy (every mass and inertia x2), joint subsets and the shortened "no front foot"
  geometry of the 4dof/2dof models (docs/reference.md, 'Cheetah bodies'); the squat task adds its
  own visual target;
* FullCheetah (box torso, four legs, 14 kg) and FullCheetahHeavy (docs/reference.md, 'FullCheetahHeavy and gaits':
  explicit masses, 52.04 kg, lower gears, floor friction 0.8) with the damping
  variants.
"""

from __future__ import annotations

import mujoco
import numpy as np

from motorsynergy.bodies._spec import add_motor, compile_spec, gymnasium_asset, load_xml, set_total_mass
from motorsynergy.errors import MotorsynergyError

__all__ = [
    "FULL_CHEETAH_DAMPING",
    "FULL_CHEETAH_JOINTS",
    "HALF_CHEETAH_JOINTS",
    "HALF_CHEETAH_MODELS",
    "full_cheetah",
    "half_cheetah",
]

#: Actuated joints of the stock HalfCheetah, in actuator order.
HALF_CHEETAH_JOINTS = ("bthigh", "bshin", "bfoot", "fthigh", "fshin", "ffoot")
#: Actuated joints of the FullCheetah, in actuator order (left side, then right side).
FULL_CHEETAH_JOINTS = tuple(f"{j}{side}" for side in ("L", "R") for j in HALF_CHEETAH_JOINTS)

# Total mass the reference files force with <compiler settotalmass="14"> (docs/reference.md, 'Cheetah bodies',
# 'Squat task').
_CHEETAH_TOTAL_MASS = 14.0
# The 4dof/2dof files lengthen the front shin when they remove the front foot.
_LONG_FSHIN_HALF_LENGTH = 0.15
_LONG_FSHIN_POS = (0.09, 0.0, -0.12)

#: Leg damping per joint (bthigh, bshin, bfoot, fthigh, fshin, ffoot) of the FullCheetahHeavy files
#: (docs/reference.md, 'FullCheetahHeavy and gaits').
FULL_CHEETAH_DAMPING: dict[str, tuple[float, ...]] = {
    "heavyv3": (6.0, 4.5, 3.0, 4.5, 3.0, 1.5),  # baseline (= HalfCheetah), Energy0-v4 and Symloss*
    "heavyv4": (7.0, 5.5, 4.0, 5.5, 4.0, 2.5),  # LessSpring
    "heavyv5": (5.0, 3.5, 2.0, 3.5, 2.0, 0.5),  # MoreSpring
    "heavyv6": (7.5, 6.0, 4.5, 6.0, 4.5, 3.0),  # MinSpring: +1.5 on every joint
    "heavyv7": (4.5, 3.0, 1.5, 3.5, 2.0, 0.5),  # ExSpring: -1.5 back, -1 front
}
# FullCheetahHeavy gears per side and explicit geom masses.
_HEAVY_GEARS = (85.0, 40.0, 20.0, 70.0, 40.0, 20.0)
_HEAVY_LEG_MASSES = (3.0, 1.0, 0.5, 3.0, 1.0, 0.5)  # thigh, shin, foot (back, front)
_HEAVY_TORSO_MASSES = {"torso": 30.0, "head": 3.0, "tail": 1.0, "ear_l": 0.02, "ear_r": 0.02}
_HEAVY_FLOOR_FRICTION = 0.8
# full_cheetah_heavyReal.xml (the RealFC tasks): lighter head, stiffer front springs, more friction.
_REAL_HEAD_MASS = 1.0
_REAL_FRONT_STIFFNESS = {"fthigh": 200.0, "fshin": 150.0}
_REAL_GEOM_FRICTION = (1.0, 0.005, 0.0001)
_REAL_FLOOR_FRICTION = (3.0, 0.005, 0.0001)
#: half_cheetah_v2.xml (HalfCheetah-Energy0-v1): joint -> (range, damping, stiffness) where it differs from the
#: stock file; also gears bshin 60, bfoot 30 and a bthigh capsule of half length 0.133.
_V2_JOINTS: dict[str, tuple[tuple[float, float] | None, float | None, float | None]] = {
    "bthigh": ((-1.0, 0.7), None, None),
    "bshin": (None, None, 120.0),
    "bfoot": ((-0.5, 0.5), None, 60.0),
    "fthigh": (None, 6.0, 240.0),
    "fshin": ((-0.785, 0.785), 4.5, None),
    "ffoot": (None, 3.0, None),
}
_V2_GEARS = {"bshin": 60.0, "bfoot": 30.0}
_V2_BTHIGH_HALF_LENGTH = 0.133
#: Models of :func:`half_cheetah`.
HALF_CHEETAH_MODELS = ("stock", "v2")
# Geometry of the FullCheetah (docs/reference.md, 'Cheetah bodies').
_FC_HIP_X = {"b": -0.5, "f": 0.45}
_FC_SIDE_Y = {"L": 0.1, "R": -0.1}


def _stock_cheetah() -> mujoco.MjSpec:
    spec = load_xml(gymnasium_asset("half_cheetah.xml"))
    spec.compiler.settotalmass = -1  # masses are set explicitly below (mujoco 4 deprecates the attribute)
    return spec


def half_cheetah(
    *, front_foot: bool = True, total_mass: float = _CHEETAH_TOTAL_MASS, model: str = "stock"
) -> mujoco.MjSpec:
    """The planar HalfCheetah of Gymnasium (docs/reference.md, 'Cheetah bodies'), optionally without its front
    foot.

    Parameters
    ----------
    front_foot : bool, default=True
        ``False`` builds the geometry of the reference ``half_cheetah_4dof.xml`` (docs/reference.md,
        'Cheetah bodies'): the ``ffoot`` body is removed and the front shin capsule is lengthened (half
        length 0.15 at (0.09, 0, -0.12) instead of 0.106 at (0.065, 0, -0.09)).
    total_mass : float, default=14.0
        Total compiled mass in kg; every mass and inertia is scaled by one factor, as
        the reference ``settotalmass`` did (28 gives HalfCheetahHeavy, docs/reference.md, 'Cheetah bodies').
    model : {"stock", "v2"}, default="stock"
        "v2" builds the reference's second HalfCheetah file ``half_cheetah_v2.xml`` (used only by
        HalfCheetah-Energy0-v1, docs/reference.md, 'Run task'): bthigh range [-1, 0.7] and capsule half length
        0.133, bshin stiffness 120, bfoot range ±0.5 and stiffness 60, fthigh damping 6 and stiffness 240, fshin
        damping 4.5 and range ±0.785, ffoot damping 3, gears bshin 60 and bfoot 30.

    Returns
    -------
    mujoco.MjSpec
        nq = nv = 9 (8 without the front foot); actuators in the order
        :data:`HALF_CHEETAH_JOINTS`; timestep 0.01, Euler.
    """
    if model not in HALF_CHEETAH_MODELS:
        raise MotorsynergyError(
            f"unknown HalfCheetah model {model!r}", where="model", fix=f"choose among {HALF_CHEETAH_MODELS}"
        )
    spec = _stock_cheetah()
    if model == "v2":
        _edit_v2(spec)
    if not front_foot:
        spec.delete(spec.body("ffoot"))  # also drops the ffoot actuator
        fshin = spec.geom("fshin")
        fshin.size = [fshin.size[0], _LONG_FSHIN_HALF_LENGTH, 0.0]
        fshin.pos = list(_LONG_FSHIN_POS)
    set_total_mass(spec, total_mass)
    return spec


def _edit_v2(spec: mujoco.MjSpec) -> None:
    """The joint, gear and geometry edits that turn the stock file into ``half_cheetah_v2.xml``."""
    for name, (rng, damping, stiffness) in _V2_JOINTS.items():
        joint = spec.joint(name)
        if rng is not None:
            joint.range = list(rng)
        if damping is not None:
            joint.damping = [damping, 0.0, 0.0]
        if stiffness is not None:
            joint.stiffness = [stiffness, 0.0, 0.0]
    for act in spec.actuators:
        if act.target in _V2_GEARS:
            act.gear = [_V2_GEARS[act.target], 0, 0, 0, 0, 0]
    bthigh = spec.geom("bthigh")
    bthigh.size = [bthigh.size[0], _V2_BTHIGH_HALF_LENGTH, 0.0]


def full_cheetah(*, heavy: bool = False, damping_preset: str = "heavyv3", real: bool = False) -> mujoco.MjSpec:
    """The planar four-legged cheetah (docs/reference.md, 'Cheetah bodies'), or its 52 kg version
    (docs/reference.md, 'FullCheetahHeavy and gaits').

    Built from the stock HalfCheetah: the torso capsule and head become a box torso
    (half sizes 0.6, 0.2, 0.05), a head sphere, a tail and two ears; each of the four
    legs copies the HalfCheetah leg (geometry, ranges, springs), the left legs at
    y = +0.1 and the right legs at y = -0.1, front hips at x = +0.45 and back hips at
    x = -0.5. The root stays planar (rootx, rootz, rooty).

    Parameters
    ----------
    heavy : bool, default=False
        ``False``: FullCheetah, 14 kg by density (torso 10.1759 kg), HalfCheetah gears
        120/90/60/120/60/30. ``True``: FullCheetahHeavy ``full_cheetah_heavyv*.xml`` —
        explicit masses (torso body 34.04 kg, thigh 3, shin 1, foot 0.5; total
        52.04 kg), gears 85/40/20/70/40/20, floor friction 0.8.
    damping_preset : {"heavyv3", "heavyv4", "heavyv5", "heavyv6", "heavyv7"}, default="heavyv3"
        Leg damping preset of :data:`FULL_CHEETAH_DAMPING` (heavy only; "heavyv6" is
        MinSpring, "heavyv7" ExSpring). Stiffness is the same in all of them.
    real : bool, default=False
        Heavy only: the reference's ``full_cheetah_heavyReal.xml`` of the RealFC tasks (docs/reference.md,
        'Other reference ids'): head 1 kg (total 50.04 kg), front stiffness fthigh 200 and fshin 150, geom
        friction (1, 0.005, 0.0001) and floor friction (3, 0.005, 0.0001); damping and gears as "heavyv3".

    Returns
    -------
    mujoco.MjSpec
        nq = nv = 15, nu = 12 in the order :data:`FULL_CHEETAH_JOINTS`.
    """
    if damping_preset not in FULL_CHEETAH_DAMPING:
        raise MotorsynergyError(
            f"unknown damping preset {damping_preset!r}",
            where="damping_preset",
            fix=f"choose among {sorted(FULL_CHEETAH_DAMPING)}",
        )
    if real and not (heavy and damping_preset == "heavyv3"):
        raise MotorsynergyError(
            "real=True is the heavy RealFC model with the baseline damping",
            where="real",
            fix="use heavy=True and damping_preset='heavyv3' with real=True",
        )
    stock = _stock_cheetah()
    legs = _stock_legs(stock)
    gears = {a.target: float(a.gear[0]) for a in stock.actuators}
    spec = stock
    torso = _box_torso(spec)
    damp = FULL_CHEETAH_DAMPING[damping_preset] if heavy else tuple(leg[8] for leg in legs)
    _add_legs(torso, legs, damp, heavy=heavy, real=real)
    for side in ("L", "R"):
        for k, name in enumerate(HALF_CHEETAH_JOINTS):
            add_motor(spec, name + side, _HEAVY_GEARS[k] if heavy else gears[name])
    if heavy:
        _heavy_masses_and_friction(spec, real=real)
    else:
        set_total_mass(spec, _CHEETAH_TOTAL_MASS)
    return spec


def _stock_legs(stock: mujoco.MjSpec) -> list[tuple]:
    """The HalfCheetah's leg links: (name, parent, body pos, geom pos, geom quat, geom size, rgba, joint range,
    damping, stiffness), in joint order."""
    stock_model = compile_spec(stock, where="half_cheetah.xml")
    legs = []
    for name in HALF_CHEETAH_JOINTS:
        body_id = stock_model.body(name).id
        geom = stock_model.geom(name)
        joint = stock.joint(name)
        legs.append(
            (
                name,
                stock_model.body(stock_model.body_parentid[body_id]).name,
                stock_model.body_pos[body_id].copy(),
                geom.pos.copy(),
                geom.quat.copy(),
                geom.size.copy(),
                geom.rgba.copy(),
                np.array(joint.range),
                float(joint.damping[0]),
                float(joint.stiffness[0]),
            )
        )
    return legs


def _box_torso(spec: mujoco.MjSpec) -> mujoco.MjsBody:
    """The stock legs and torso geoms removed, a box torso with head, tail and ears added; the torso body."""
    spec.delete(spec.body("bthigh"))
    spec.delete(spec.body("fthigh"))
    spec.delete(spec.geom("torso"))
    spec.delete(spec.geom("head"))
    spec.geom("floor").size = [400.0, 400.0, 40.0]
    torso = spec.body("torso")
    box = mujoco.mjtGeom.mjGEOM_BOX
    torso.add_geom(name="torso", type=box, size=[0.6, 0.2, 0.05])
    torso.add_geom(name="head", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.146, 0, 0], pos=[0.55, 0, 0.15])
    tail = torso.add_geom(
        name="tail", type=mujoco.mjtGeom.mjGEOM_CAPSULE, size=[0.046, 0.05, 0], pos=[-0.55, 0, 0.1]
    )
    tail.alt.axisangle = [0.0, 1.0, 0.0, -0.87]
    tail.alt.type = mujoco.mjtOrientation.mjORIENTATION_AXISANGLE
    torso.add_geom(name="ear_l", type=box, size=[0.025, 0.025, 0.03], pos=[0.55, 0.07, 0.29])
    torso.add_geom(name="ear_r", type=box, size=[0.025, 0.025, 0.03], pos=[0.55, -0.07, 0.29])
    return torso


def _add_legs(torso: mujoco.MjsBody, legs: list[tuple], damp: tuple[float, ...], *, heavy: bool,
              real: bool) -> None:
    """Four copies of the HalfCheetah leg: left (``L``, y = +0.1) and right (``R``, y = -0.1) pairs of a back
    leg at x = -0.5 and a front leg at x = +0.45."""
    for side in ("L", "R"):
        bodies = {"torso": torso}
        for k, (name, parent, bpos, gpos, gquat, gsize, rgba, jrange, _, stiff) in enumerate(legs):
            pos = bpos.copy()
            if parent == "torso":
                pos = np.array([_FC_HIP_X[name[0]], _FC_SIDE_Y[side], 0.0])
            else:
                parent = parent + side
            if real:
                stiff = _REAL_FRONT_STIFFNESS.get(name, stiff)
            body = bodies[parent].add_body(name=name + side, pos=pos)
            body.add_joint(
                name=name + side,
                type=mujoco.mjtJoint.mjJNT_HINGE,
                axis=[0, 1, 0],
                range=jrange,
                damping=[damp[k], 0, 0],
                stiffness=[stiff, 0, 0],
            )
            geom = body.add_geom(
                name=name + side, type=mujoco.mjtGeom.mjGEOM_CAPSULE, size=gsize, pos=gpos, quat=gquat, rgba=rgba
            )
            if heavy:
                geom.mass = _HEAVY_LEG_MASSES[k]
            bodies[name + side] = body


def _heavy_masses_and_friction(spec: mujoco.MjSpec, *, real: bool) -> None:
    """FullCheetahHeavy's explicit masses and floor friction (and the RealFC head mass and frictions)."""
    for gname, mass in _HEAVY_TORSO_MASSES.items():
        spec.geom(gname).mass = mass
    floor = spec.geom("floor")
    floor.friction = [_HEAVY_FLOOR_FRICTION, floor.friction[1], floor.friction[2]]
    spec.geom("torso").rgba = [0.8, 0.3, 0.3, 1.0]
    if real:
        spec.geom("head").mass = _REAL_HEAD_MASS
        for geom in spec.geoms:
            geom.friction = list(_REAL_FLOOR_FRICTION if geom.name == "floor" else _REAL_GEOM_FRICTION)
