"""The registry of named environments: every id of the reference, and user agents.

Each id is one entry of :data:`ENV_SPECS`, built from the id table (:mod:`motorsynergy.tasks.ids`): a reward
family (a task class), flat keyword arguments (task weights and body parameters together) and the analysis
agent. On import, every id is registered in Gymnasium as ``motorsynergy/<id>`` with the lazy entry point
:func:`create_env` and ``max_episode_steps=1000``; :func:`create_env` is the one place where the flat keywords
are split into the body's and the task's. Variants are entries, not subclasses, so that one id is one line of
data. Importing this module changes no warning filter.

Family names ("HalfCheetah", "FullCheetahHeavy", "RealArm7dof", ...) are accepted by
:func:`make` too: they build the family's base id (:data:`FAMILIES`), so that
``make("HalfCheetah", joints=[...], mass_scale=2, energy_weight=0.3)`` needs no new id.
"""

from __future__ import annotations

import difflib
import json
import os
import warnings
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym

from motorsynergy import bodies
from motorsynergy.errors import MotorsynergyError, closest_names
from motorsynergy.tasks.ids import ID_TABLE, abbreviate

__all__ = [
    "ENTRY_POINTS",
    "ENV_SPECS",
    "EPISODE_STEPS",
    "FAMILIES",
    "IdSpec",
    "abbreviate",
    "create_env",
    "env_ids",
    "gym_id",
    "load_agents",
    "make",
    "parse_overrides",
    "register_agent",
    "resolve",
    "resolve_env",
    "unregister_agent",
]

#: Every paper env lasts exactly this many steps and never terminates (docs/reference.md, 'Ids and episodes').
EPISODE_STEPS = 1000
NAMESPACE = "motorsynergy"

#: Reward family name -> its task class (``module:Class``), imported when an env of the family is made.
ENTRY_POINTS = {
    "run": "motorsynergy.tasks.cheetah:CheetahEnv",
    "squat": "motorsynergy.tasks.squat:SquatEnv",
    "track": "motorsynergy.tasks.arm:ArmEnv",
    "ant": "motorsynergy.tasks.ant:AntEnv",
    "locomotion": "motorsynergy.tasks.locomotion:LocomotionEnv",
}


@dataclass(frozen=True)
class IdSpec:
    """One registered id: its reward family, keyword arguments and analysis agent (named so as not to shadow
    Gymnasium's own ``EnvSpec``)."""

    env_id: str
    """Registered id, ``Domain-Task-vN`` as in the papers."""
    family: str
    """Key of :data:`ENTRY_POINTS` (the reward family)."""
    kwargs: dict[str, Any] = field(default_factory=dict)
    """Flat keyword arguments of the entry point (task weights and body parameters)."""
    analysis_agent: str = "custom"
    """Key of the synergy settings table."""
    paper: str = ""
    """Which paper (P1, P2, P3) used the id; empty for the other reference ids and user agents."""
    reduced_agent: str | None = None
    """The analysis agent of a ``joints`` subset of ``n`` joints, a ``{n}`` template (``"HC{n}dof"``)."""

    @property
    def entry_point(self) -> str:
        return ENTRY_POINTS[self.family]

    @property
    def domain(self) -> str:
        return self.env_id.split("-", 1)[0]


#: Every registered id -> its spec, in registration order (the rows of :data:`motorsynergy.tasks.ids.ID_TABLE`).
ENV_SPECS: dict[str, IdSpec] = {
    row.env_id: IdSpec(row.env_id, row.family, row.kwargs, row.analysis_agent, row.paper, row.reduced_agent)
    for row in ID_TABLE
}
_SHIPPED = frozenset(ENV_SPECS)
#: Family name -> the id whose settings :func:`make` uses for it: the first id of each domain (Energy0-v0 or the
#: paper's base version).
FAMILIES: dict[str, str] = {}
for _id in ENV_SPECS:
    FAMILIES.setdefault(_id.split("-", 1)[0], _id)
FAMILIES["FullCheetahHeavy"] = "FullCheetahHeavy-Energy0-v4"


# ------------------------------------------------------------------------------------------------- API
def gym_id(env_id: str) -> str:
    """The Gymnasium id of a motorsynergy id: ``motorsynergy/<id>``.

    Gymnasium reads the version as a number, so ``-v00`` (the reference's "ctrl cost 0" versions) would be
    ``-v0``; such ids are registered unversioned, with ``_v00`` in the name.

    >>> gym_id("HalfCheetah-Energy0-v0"), gym_id("FullCheetahHeavy-Energy0-v00")
    ('motorsynergy/HalfCheetah-Energy0-v0', 'motorsynergy/FullCheetahHeavy-Energy0_v00')
    """
    stem, _, version = env_id.rpartition("-v")
    if stem and version.isdigit() and len(version) > 1 and version.startswith("0"):
        return f"{NAMESPACE}/{stem}_v{version}"
    return f"{NAMESPACE}/{env_id}"


def family_class(family: str) -> type:
    """The task class of a reward family (imported on first use)."""
    if family not in ENTRY_POINTS:
        raise MotorsynergyError(
            f"unknown reward family {family!r}", where="family", fix=f"use one of {sorted(ENTRY_POINTS)}"
        )
    return gym.envs.registration.load_env_creator(ENTRY_POINTS[family])


def split_parameters(family: str, params: dict[str, Any]) -> tuple[str | None, dict[str, Any], dict[str, Any]]:
    """``(body, body parameters, task parameters)`` of flat keyword arguments; an unknown name raises.

    A name is a body parameter if the body's builder (or the common body edits) takes it
    (:func:`motorsynergy.bodies.body_parameters`), else a task parameter if the family takes it
    (:meth:`motorsynergy.tasks.BodyEnv.task_parameters`).
    """
    cls = family_class(family)
    params = dict(params)
    body = params.pop("body", None)
    body_keys = bodies.body_parameters(body or cls.default_body)
    task_keys = cls.task_parameters()
    body_params = {k: v for k, v in params.items() if k in body_keys}
    task_params = {k: v for k, v in params.items() if k in task_keys and k not in body_keys}
    unknown = sorted(set(params) - set(body_params) - set(task_params))
    if unknown:
        internal = ("body", "env_id", "render_mode", "width", "height")  # not for users
        options = sorted(set(body_keys) | {k for k in task_keys if k not in internal})
        raise MotorsynergyError(
            f"unknown parameter(s) {unknown} for {cls.__name__} with body {body or cls.default_body!r}"
            f"{closest_names(unknown, options)}",
            where=f"{cls.__name__}(...)",
            fix=f"use parameters among {options}",
        )
    return body, body_params, task_params


def create_env(family: str, **params: Any) -> gym.Env:
    """Build an env of ``family`` from flat keyword arguments (the entry point of every registered id)."""
    body, body_params, task_params = split_parameters(family, params)
    return family_class(family)(body, body_params=body_params, **task_params)


def _gym_register(spec: IdSpec) -> None:
    gym.register(  # through synergy_space.build: `synergies=W` gives the env in synergy space
        id=gym_id(spec.env_id),
        entry_point="motorsynergy.tasks.synergy_space:build",
        kwargs=dict(spec.kwargs, family=spec.family, env_id=spec.env_id, analysis_agent=spec.analysis_agent,
                    entry_point=f"{__name__}:create_env"),
        max_episode_steps=EPISODE_STEPS,
        disable_env_checker=True,
    )


def env_ids(paper: str | None = None) -> list[str]:
    """Registered ids in registration order; ``paper="P1"`` etc. keeps the ids that paper used."""
    return [k for k, s in ENV_SPECS.items() if paper is None or s.paper == paper]


def _suggestions(env_id: str) -> list[str]:
    """Ids close to ``env_id`` that can run: ours, family names, and the newest version of each Gymnasium id.

    Gymnasium keeps retired versions registered (``HalfCheetah-v2``/``v3`` need the long-gone mujoco-py)
    and our ids also appear as ``motorsynergy/<id>``; neither is worth suggesting.
    """
    newest: dict[str, tuple[int, str]] = {}
    for key, spec in gym.registry.items():
        if spec.namespace is not None:
            continue
        version = spec.version if spec.version is not None else -1
        if version >= newest.get(spec.name, (-2, ""))[0]:
            newest[spec.name] = (version, key)
    known = [*ENV_SPECS, *FAMILIES, *(key for _, key in newest.values())]
    return difflib.get_close_matches(env_id, known, n=5, cutoff=0.5)


def resolve(env_id: str) -> IdSpec:
    """The spec of a registered id or family name; an unknown name lists the closest ones that can run."""
    if env_id in ENV_SPECS:
        return ENV_SPECS[env_id]
    if env_id in FAMILIES:
        base = ENV_SPECS[FAMILIES[env_id]]
        return IdSpec(env_id, base.family, base.kwargs, base.analysis_agent, base.paper, base.reduced_agent)
    close = _suggestions(env_id.removeprefix(f"{NAMESPACE}/"))
    raise MotorsynergyError(
        f"unknown environment id {env_id!r}" + (f"; closest: {', '.join(close)}" if close else ""),
        where="env_id",
        fix="run `motorsynergy envs` for every id, or register your own with motorsynergy.tasks.register_agent",
    )


def resolve_env(env_id: str, overrides: dict[str, Any] | None = None) -> tuple[str, dict[str, Any]]:
    """The one env resolver: ``(gymnasium id, keyword arguments)`` that :func:`make` passes to ``gymnasium.make``.

    Every layer builds its envs through this (training, rollouts, the commands), so an id means the
    same env everywhere. Accepted: a motorsynergy id, a family name (``"HalfCheetah"``: the family's
    base id with ``env_id`` set to the family name), or any other Gymnasium id (passed through).
    A HalfCheetah-body id or family given ``joints`` gets the analysis agent of the reference's reduced
    cheetahs (``HC<n>dof``, ``HCsquat<n>dof``) unless ``analysis_agent`` is given, so that the analysis
    of such a run reads the settings of its joint count.

    >>> resolve_env("HalfCheetah", {"joints": ["bthigh", "fthigh"]})
    ('motorsynergy/HalfCheetah-Energy0-v0', {'env_id': 'HalfCheetah', 'joints': ['bthigh', 'fthigh'], \
'analysis_agent': 'HC2dof'})
    >>> resolve_env("HalfCheetah-v5")
    ('HalfCheetah-v5', {})
    """
    overrides = dict(overrides or {})
    name = env_id.removeprefix(f"{NAMESPACE}/")
    if name not in ENV_SPECS and name not in FAMILIES and env_id in gym.registry:
        return env_id, overrides  # a plain Gymnasium id
    spec = resolve(name)
    target = gym_id(spec.env_id)
    if spec.env_id not in ENV_SPECS:  # a family name: build from the base id's settings
        target = gym_id(FAMILIES[spec.env_id])
        overrides = {"env_id": spec.env_id} | overrides
    if "joints" in overrides and "analysis_agent" not in overrides and spec.reduced_agent:
        overrides["analysis_agent"] = spec.reduced_agent.format(n=len(overrides["joints"]))
    return target, overrides


def make(env_id: str, **overrides: Any) -> gym.Env:
    """Build an environment by id or family name, with keyword overrides of any task or body parameter.

    ``make("HalfCheetah-Energy0-v0")`` equals ``gymnasium.make("motorsynergy/HalfCheetah-Energy0-v0")``
    (a ``TimeLimit`` of 1000 steps around the env). ``make("HalfCheetah", joints=["bthigh", "fthigh"],
    mass_scale=2, energy_weight=0.3)`` builds a variant without registering anything; the names are
    resolved by :func:`resolve_env` (a HalfCheetah with ``joints`` gets the analysis agent ``HC<n>dof``).
    Plain Gymnasium ids (``"HalfCheetah-v5"``) are built by Gymnasium.
    ``make(id, synergies=W[, synergy_mean=mu, synergy_scale=s])`` acts in synergy space
    (:class:`motorsynergy.tasks.synergy_space.SynergyActionWrapper`).
    """
    target, kwargs = resolve_env(env_id, overrides)
    try:
        with warnings.catch_warnings():  # every version is a paper id, none is "out of date"
            warnings.filterwarnings("ignore", message=".*is out of date.*")
            return gym.make(target, **kwargs)
    except MotorsynergyError:
        raise
    except TypeError as exc:
        raise MotorsynergyError(f"bad parameters for {env_id!r}: {exc}", where=env_id) from exc


def unregister_agent(env_id: str) -> None:
    """Remove an id added by :func:`register_agent` (the shipped ids stay)."""
    if env_id in ENV_SPECS and env_id not in _SHIPPED:
        del ENV_SPECS[env_id]
        for family, base in list(FAMILIES.items()):
            if base == env_id:
                del FAMILIES[family]
        gym.registry.pop(gym_id(env_id), None)


def register_agent(
    env_id: str,
    *,
    family: str = "run",
    analysis_agent: str | None = None,
    reduced_agent: str | None = None,
    overwrite: bool = False,
    **kwargs: Any,
) -> IdSpec:
    """Register a new agent: a body (e.g. ``body="xml", path="my_robot.xml"``) plus a task and its weights.

    The id must look like ``Name-Task-vN``. ``family`` picks the reward family of
    :data:`ENTRY_POINTS` ("run", "squat", "track", "ant", "locomotion"); ``kwargs`` are that family's
    weights and the body's parameters. The body is built once now, so that a file that
    does not compile fails here with MuJoCo's message and the file name.

    ``analysis_agent`` is the row of the synergy settings table its runs are analysed with (default: the
    domain's reference abbreviation, e.g. ``HC`` for ``HalfCheetah...``); ``reduced_agent`` a ``{n}``
    template for its ``joints`` subsets (``"HC{n}dof"``; default: a HalfCheetah body's, else none).
    """
    family_class(family)  # an unknown family raises here
    parts = env_id.split("-")
    if len(parts) < 3 or not parts[-1].startswith("v") or not parts[-1][1:].isdigit():
        raise MotorsynergyError(
            f"env id {env_id!r} must look like Name-Task-vN", where="env_id", fix="e.g. 'MyBot-Energy0-v0'"
        )
    if env_id in ENV_SPECS and not overwrite:
        raise MotorsynergyError(f"{env_id!r} is already registered", where="env_id", fix="pick another name")
    if "path" in kwargs:
        kwargs["path"] = str(Path(kwargs["path"]).expanduser().resolve())
    if reduced_agent is None and kwargs.get("body") == "half_cheetah":
        reduced_agent = "HCsquat{n}dof" if family == "squat" else "HC{n}dof"
    spec = IdSpec(env_id, family, dict(kwargs), analysis_agent or abbreviate(parts[0]), "", reduced_agent)
    create_env(family, **spec.kwargs, env_id=env_id).close()  # build it once: errors surface now, not in training
    ENV_SPECS[env_id] = spec
    FAMILIES.setdefault(parts[0], env_id)
    if gym_id(env_id) in gym.registry:
        del gym.registry[gym_id(env_id)]
    _gym_register(spec)
    return spec


def load_agents(path: str | os.PathLike[str]) -> list[IdSpec]:
    """Register the agents of a JSON file: a list of objects ``{"env_id": ..., "family": ..., <kwargs>}``.

    Relative ``path`` entries inside the file are taken relative to the file.
    """
    path = Path(path)
    try:
        entries = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise MotorsynergyError(f"cannot read the agents file: {exc}", where=str(path)) from exc
    if isinstance(entries, dict):
        entries = [entries]
    specs = []
    for k, entry in enumerate(entries):
        if not isinstance(entry, dict) or "env_id" not in entry:
            raise MotorsynergyError(f"entry {k} must be an object with an 'env_id'", where=str(path))
        entry = dict(entry)
        if "path" in entry and not Path(entry["path"]).is_absolute():
            entry["path"] = str(path.parent / entry["path"])
        specs.append(register_agent(entry.pop("env_id"), **entry))
    return specs


def parse_overrides(items: Iterable[str] | None) -> dict[str, Any]:
    r"""``["mass_scale=2", "joints=[\"bthigh\"]"]`` -> ``{"mass_scale": 2, "joints": ["bthigh"]}`` (JSON values).

    A value that is not JSON is kept as a string (``gait=trot``).

    >>> parse_overrides(["mass_scale=2", "gait=trot", 'joints=["bthigh", "fthigh"]', "target_speed=null"])
    {'mass_scale': 2, 'gait': 'trot', 'joints': ['bthigh', 'fthigh'], 'target_speed': None}
    """
    out: dict[str, Any] = {}
    for item in items or ():
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise MotorsynergyError(
                f"override {item!r} must be KEY=VALUE", where="--set", fix="e.g. --set mass_scale=2"
            )
        try:
            out[key.strip()] = json.loads(value)
        except json.JSONDecodeError:
            out[key.strip()] = value
    return out


def _register_all(specs: Sequence[IdSpec]) -> None:
    for spec in specs:
        if gym_id(spec.env_id) not in gym.registry:
            _gym_register(spec)


_register_all(list(ENV_SPECS.values()))
