"""Tasks: Gymnasium environments on the bodies of :mod:`motorsynergy.bodies`.

Importing this package registers every id of the three papers in Gymnasium as
``motorsynergy/<id>`` (lazy entry points). Build one with :func:`make`::

    import motorsynergy.tasks as tasks
    env = tasks.make("HalfCheetah-Energy0-v0")
    env = tasks.make("HalfCheetah", joints=["bthigh", "fthigh"], mass_scale=2, energy_weight=0.3)
    env.unwrapped.task_info          # TaskInfo(env_id=..., joint_names=..., analysis_agent="HC", ...)

Families (one class each, variants are registry entries): :class:`CheetahEnv` (run and
target speed, gait coupling), :class:`SquatEnv`, :class:`ArmEnv` (target tracking),
:class:`AntEnv` (run and squat), :class:`LocomotionEnv` (gym's v3 walkers, terminating).
"""

from __future__ import annotations

from motorsynergy.tasks.base import CONTACT_FORCES, BodyEnv, TaskInfo
from motorsynergy.tasks.registry import (
    ENV_SPECS,
    EPISODE_STEPS,
    FAMILIES,
    IdSpec,
    abbreviate,
    env_ids,
    load_agents,
    make,
    parse_overrides,
    register_agent,
    resolve,
    resolve_env,
    unregister_agent,
)

__all__ = [
    "CONTACT_FORCES",
    "ENV_SPECS",
    "EPISODE_STEPS",
    "FAMILIES",
    "AntEnv",
    "ArmEnv",
    "BodyEnv",
    "CheetahEnv",
    "IdSpec",
    "LocomotionEnv",
    "SquatEnv",
    "TaskInfo",
    "abbreviate",
    "env_ids",
    "load_agents",
    "make",
    "parse_overrides",
    "register_agent",
    "resolve",
    "resolve_env",
    "unregister_agent",
]


def __getattr__(name: str):  # the env classes load lazily, like Gymnasium's entry points
    if name == "CheetahEnv":
        from motorsynergy.tasks.cheetah import CheetahEnv

        return CheetahEnv
    if name == "SquatEnv":
        from motorsynergy.tasks.squat import SquatEnv

        return SquatEnv
    if name == "ArmEnv":
        from motorsynergy.tasks.arm import ArmEnv

        return ArmEnv
    if name == "AntEnv":
        from motorsynergy.tasks.ant import AntEnv

        return AntEnv
    if name == "LocomotionEnv":
        from motorsynergy.tasks.locomotion import LocomotionEnv

        return LocomotionEnv
    raise AttributeError(name)
