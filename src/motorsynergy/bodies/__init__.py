"""Bodies: MuJoCo models built from parameters with ``mujoco.MjSpec``.

A body is a function that returns an ``MjSpec``; it knows nothing about rewards or
observations (those belong to :mod:`motorsynergy.tasks`). :func:`build` looks a
body up by name and applies the edits every body accepts:

``joints``
    actuated joints to keep, in any order of the body's actuators; the others are
    welded at their qpos0 (their actuators are removed, the geometry stays);
``mass_scale``
    factor on every mass and inertia;
``gear``, ``damping``, ``stiffness``, ``armature``
    a number for every actuated joint, or a mapping joint -> number.

Bodies (:data:`BODIES`): ``half_cheetah``, ``full_cheetah``, ``vertical_arm``,
``real_arm``, ``long_ant``, ``ant``, ``walker2d``, ``humanoid``, and ``xml`` (a user's own MuJoCo file,
``path=...``).

>>> from motorsynergy.bodies import build, compile_body
>>> model = compile_body(build("half_cheetah", joints=["bthigh", "fthigh"], mass_scale=2.0))
>>> model.nu, round(float(model.body_mass.sum()), 6)
(2, 28.0)
"""

from __future__ import annotations

import inspect
import os
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import mujoco

from motorsynergy.bodies._spec import (
    actuated_joints,
    apply_joint_values,
    compile_spec,
    load_xml,
    scale_masses,
    weld_joints,
)
from motorsynergy.bodies.ant import ANT_JOINTS, STOCK_ANT_JOINTS, ant, long_ant
from motorsynergy.bodies.arm import REAL_ARM_JOINTS, VERTICAL_ARM_LAYOUTS, real_arm, vertical_arm
from motorsynergy.bodies.cheetah import (
    FULL_CHEETAH_DAMPING,
    FULL_CHEETAH_JOINTS,
    HALF_CHEETAH_JOINTS,
    full_cheetah,
    half_cheetah,
)
from motorsynergy.bodies.walker import HUMANOID_JOINTS, WALKER_JOINTS, humanoid, walker2d
from motorsynergy.errors import MotorsynergyError, closest_names

__all__ = [
    "ANT_JOINTS",
    "BODIES",
    "COMMON_PARAMETERS",
    "FULL_CHEETAH_DAMPING",
    "FULL_CHEETAH_JOINTS",
    "HALF_CHEETAH_JOINTS",
    "HUMANOID_JOINTS",
    "REAL_ARM_JOINTS",
    "STOCK_ANT_JOINTS",
    "VERTICAL_ARM_LAYOUTS",
    "WALKER_JOINTS",
    "ant",
    "body_parameters",
    "build",
    "compile_body",
    "from_xml",
    "full_cheetah",
    "half_cheetah",
    "humanoid",
    "long_ant",
    "real_arm",
    "vertical_arm",
    "walker2d",
]


def from_xml(*, path: str | os.PathLike[str]) -> mujoco.MjSpec:
    """A user's own MuJoCo XML file as a body (parsed now; compile errors name the file)."""
    spec = load_xml(path)
    compile_spec(spec, where=str(Path(path)))  # fail early, with MuJoCo's message and the file
    return spec


#: Body name -> builder (keyword-only parameters, returns an ``MjSpec``).
BODIES: dict[str, Callable[..., mujoco.MjSpec]] = {
    "half_cheetah": half_cheetah,
    "full_cheetah": full_cheetah,
    "vertical_arm": vertical_arm,
    "real_arm": real_arm,
    "long_ant": long_ant,
    "ant": ant,
    "walker2d": walker2d,
    "humanoid": humanoid,
    "xml": from_xml,
}

#: Edits that :func:`build` applies to every body, with their defaults.
COMMON_PARAMETERS: dict[str, Any] = {
    "joints": None,
    "mass_scale": 1.0,
    "gear": None,
    "damping": None,
    "stiffness": None,
    "armature": None,
}


def body_parameters(name: str) -> dict[str, Any]:
    """Every parameter :func:`build` accepts for body ``name``, with its default."""
    builder = _builder(name)
    own = {
        p.name: (None if p.default is inspect.Parameter.empty else p.default)
        for p in inspect.signature(builder).parameters.values()
    }
    return own | COMMON_PARAMETERS


def _builder(name: str) -> Callable[..., mujoco.MjSpec]:
    if name not in BODIES:
        import difflib

        close = difflib.get_close_matches(name, list(BODIES), n=3, cutoff=0.3)
        raise MotorsynergyError(
            f"unknown body {name!r}",
            where="body",
            fix=f"use one of {sorted(BODIES)}" + (f" (closest: {close})" if close else ""),
        )
    return BODIES[name]


def build(
    name: str,
    *,
    joints: Sequence[str] | None = None,
    mass_scale: float = 1.0,
    gear: float | Mapping[str, float] | None = None,
    damping: float | Mapping[str, float] | None = None,
    stiffness: float | Mapping[str, float] | None = None,
    armature: float | Mapping[str, float] | None = None,
    **params: Any,
) -> mujoco.MjSpec:
    """Build body ``name`` with its own ``params`` and the common edits (module docstring)."""
    builder = _builder(name)
    accepted = set(inspect.signature(builder).parameters)
    unknown = sorted(set(params) - accepted)
    if unknown:
        options = sorted(accepted | set(COMMON_PARAMETERS))
        raise MotorsynergyError(
            f"body {name!r} has no parameter(s) {unknown}{closest_names(unknown, options)}",
            where=f"body {name}",
            fix=f"use parameters among {options}",
        )
    spec = builder(**params)
    scale_masses(spec, float(mass_scale))
    if joints is not None:
        actuated = actuated_joints(spec)
        joints = list(joints)
        missing = [j for j in joints if j not in actuated]
        if missing or not joints or len(set(joints)) != len(joints):
            raise MotorsynergyError(
                f"joints must be distinct actuated joints of {name!r}, got {joints}",
                where="joints",
                fix=f"choose a non-empty subset of {actuated}",
            )
        weld_joints(spec, [j for j in actuated if j not in joints])
    apply_joint_values(spec, gear=gear, damping=damping, stiffness=stiffness, armature=armature)
    return spec


def compile_body(spec: mujoco.MjSpec, where: str = "body") -> mujoco.MjModel:
    """Compile a built body; a failure raises :class:`MotorsynergyError` with MuJoCo's message."""
    return compile_spec(spec, where=where)
