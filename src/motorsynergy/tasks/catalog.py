"""Tables generated from the bodies: the list of ids and the joint table of one id.

Generated, not hand-written, so that they cannot drift from the models.
"""

from __future__ import annotations

import difflib
import fnmatch
import inspect
from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np

from motorsynergy.errors import MotorsynergyError
from motorsynergy.tasks.registry import ENV_SPECS, FAMILIES, make, resolve

__all__ = ["describe", "env_table", "filter_ids"]

#: Constructor parameters that are plumbing, not task or body settings (not shown to users).
_INTERNAL = ("self", "env_id", "analysis_agent", "render_mode", "width", "height", "body_params")


def filter_ids(patterns: Sequence[str], ids: Iterable[str] | None = None) -> list[str]:
    """The ids matching any pattern: a glob (``*Squat*-v0``) or else a substring (``ant``), both in any case.

    A family name is also an exact match (``HalfCheetah`` lists that family's ids). No pattern: all ids.

    >>> filter_ids(["AntSquaT*"])
    ['AntSquaT-Energy0-v0', 'AntSquaTRedundant-Energy0-v0']
    """
    ids = list(ENV_SPECS if ids is None else ids)
    if not patterns:
        return ids
    out = []
    for pattern in patterns:
        if any(c in pattern for c in "*?["):
            hits = [i for i in ids if fnmatch.fnmatchcase(i.lower(), pattern.lower())]  # any case, like substrings
        else:
            hits = [i for i in ids if pattern.lower() in i.lower()]
        if not hits:
            close = difflib.get_close_matches(pattern, [*ids, *FAMILIES], n=5, cutoff=0.5)
            raise MotorsynergyError(
                f"no environment id matches {pattern!r}" + (f"; closest: {', '.join(close)}" if close else ""),
                where=f"pattern {pattern!r}",
                fix="give part of an id (envs Ant), a glob (envs '*Squat*'), or no pattern for all")
        out += [i for i in hits if i not in out]
    return out


def env_table(ids: Iterable[str] | None = None) -> list[dict[str, Any]]:
    """One row per id: id, body, dof, obs and action sizes, reward family, energy weight, analysis agent, paper."""
    rows = []
    for env_id in ids if ids is not None else ENV_SPECS:
        spec = resolve(env_id)
        env = make(env_id)
        info = env.unwrapped.task_info
        soft = getattr(env.unwrapped, "soft_gait_penalty_weight", 0.0) and getattr(env.unwrapped, "gait", None)
        rows.append(
            {
                "id": env_id,
                "body": info.body,
                "dof": info.n_joints,
                "obs": int(env.observation_space.shape[0]),
                "act": int(env.action_space.shape[0]),
                "task": spec.family
                + (f" v*={info.target_speed:g}" if info.target_speed else "")
                + (f" {info.gait}" if info.gait else "")
                + (f" soft {soft}" if soft else ""),
                "energy_weight": f"{float(env.unwrapped.energy_weight):g}",
                "agent": info.analysis_agent,
                "paper": spec.paper,
            }
        )
        env.close()
    return rows


def describe(env_id: str, **overrides: Any) -> str:
    """A markdown description of one env: its parameters and the joint table of its compiled body."""
    spec = resolve(env_id)
    env = make(env_id, **overrides)
    u = env.unwrapped
    m = u.model
    info = u.task_info
    lines = [
        f"# {env_id}",
        "",
        f"family {spec.family} ({type(u).__name__}), body {info.body}, dt {info.dt:g} s, "
        f"obs {env.observation_space.shape[0]}, actions {info.n_joints}, analysis agent {info.analysis_agent}, "
        f"total mass {float(m.body_mass.sum()):.4f} kg",
        "",
        "parameters: " + ", ".join(f"{k}={v!r}" for k, v in _parameters(type(u), spec.kwargs | overrides).items()),
        "",
        "| action | joint | range (rad) | gear | damping | stiffness | armature |",
        "|---|---|---|---|---|---|---|",
    ]
    for i, name in enumerate(info.joint_names):
        j = m.joint(name)
        lo, hi = (float(x) for x in m.jnt_range[j.id]) if m.jnt_limited[j.id] else (-np.inf, np.inf)
        dof = m.jnt_dofadr[j.id]
        lines.append(
            f"| {i} | {name} | [{lo:.4g}, {hi:.4g}] | {m.actuator_gear[i, 0]:g} | {m.dof_damping[dof]:g} "
            f"| {m.jnt_stiffness[j.id]:g} | {m.dof_armature[dof]:g} |"
        )
    lines += ["", "| body | mass (kg) |", "|---|---|"]
    lines += [f"| {_body_name(m, b)} | {m.body_mass[b]:.4f} |" for b in range(1, m.nbody)]
    env.close()
    return "\n".join(lines)


def _parameters(cls: type, given: dict[str, Any]) -> dict[str, Any]:
    """Every task parameter with its value for this env: ``given`` first, then the family's defaults.

    Listed the same way for every id, so a weight that an id leaves at its default (``energy_weight``
    of most ids) is shown too.
    """
    defaults: dict[str, Any] = {}
    for klass in reversed(cls.__mro__):
        if "__init__" in vars(klass) and klass.__module__.startswith("motorsynergy"):
            for name, p in inspect.signature(klass.__init__).parameters.items():
                if name not in _INTERNAL and p.default is not p.empty and p.kind is p.KEYWORD_ONLY:
                    defaults[name] = p.default
    return dict(given) | {k: v for k, v in defaults.items() if k not in given}


def _body_name(m: Any, b: int) -> str:
    """A body's name; an unnamed body (the ant's leg segments) is named by its index and its parent."""
    name = m.body(b).name
    if name:
        return name
    parent = int(m.body_parentid[b])
    return f"(body {b}, in {m.body(parent).name or 'world' if parent else 'world'})"
