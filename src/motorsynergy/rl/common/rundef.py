"""What defines a run, and what a resume may change: comparison, overrides, env-kwargs checks.

Why: resuming a run with a different reward weight, learning rate or network silently mixes two
experiments under one label. A resume therefore compares everything that shapes the numbers (env
id and kwargs, algorithm and its config, the training sizes, the observation/action sizes) with
the checkpoint it continues, and refuses any difference, naming only the keys that differ
(``env_kwargs.ctrl_cost_weight: 0.1 -> 5.0``). A change made on purpose is spelled out with
``--override KEY=VALUE`` (:func:`apply_overrides`): it is allowed, applied and recorded, with the
epoch, in ``run.json``'s ``history``.

Run definitions are compared as flat dotted keys: ``{"env_kwargs": {"w": 1}}`` -> ``env_kwargs.w``.
"""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Iterable, Mapping
from typing import Any

from motorsynergy.errors import MotorsynergyError

__all__ = ["DEFINITION_KEYS", "FIXED_KEYS", "apply_overrides", "check_env_kwargs", "check_resume",
           "definition_changes",
           "flatten", "format_changes"]

#: Checkpoint-meta sections that define a run (compared on resume).
DEFINITION_KEYS = ("algo", "env_id", "env_kwargs", "obs_dim", "act_dim", "algo_config", "train")
#: Dotted keys no override can change: they fix array shapes or what the run is.
FIXED_KEYS = ("algo", "env_id", "obs_dim", "act_dim", "algo_config.hidden", "train.buffer_size")
#: Dotted keys left out of the comparison: ``algo_config.warmup_steps`` is the same number as
#: ``train.warmup_steps`` (the one used; older checkpoints stored the algorithm default beside it).
IGNORED_KEYS = frozenset({"algo_config.warmup_steps"})
#: TrainConfig fields an override may change mid-run (stored under ``train.`` in a checkpoint).
_TRAIN_FIELDS = ("batch_size", "epoch_length", "eval_episodes", "warmup_steps", "updates_per_call")
#: The value a definition key had before it was recorded (checkpoints written before the key existed).
_RECORDED_SINCE = {"train.updates_per_call": 1}
_UNSET = "(unset)"


def flatten(value: Any, prefix: str = "") -> dict[str, Any]:
    """``{"a": {"b": 1}, "c": 2}`` -> ``{"a.b": 1, "c": 2}`` (lists stay values)."""
    if isinstance(value, Mapping):
        out: dict[str, Any] = {}
        for key, item in value.items():
            out.update(flatten(item, f"{prefix}.{key}" if prefix else str(key)))
        return out
    return {prefix: list(value) if isinstance(value, tuple) else value}


def definition_changes(old: Mapping[str, Any], new: Mapping[str, Any]) -> dict[str, tuple[Any, Any]]:
    """``{dotted key: (old, new)}`` for every key of :data:`DEFINITION_KEYS` whose value differs."""
    a = {**_RECORDED_SINCE, **flatten({k: old.get(k) for k in DEFINITION_KEYS if k in old})}
    b = {**_RECORDED_SINCE, **flatten({k: new.get(k) for k in DEFINITION_KEYS if k in new})}
    changes = {}
    for key in sorted(set(a) | set(b)):
        if key in IGNORED_KEYS:
            continue
        x, y = a.get(key, _UNSET), b.get(key, _UNSET)
        if x != y:
            changes[key] = (x, y)
    return changes


def check_resume(old_meta: Mapping[str, Any], new_meta: Mapping[str, Any], overrides: Iterable[str],
                 where: str) -> dict[str, dict[str, Any]]:
    """Refuse a resume that changes the run's definition, except the keys named in ``overrides``.

    Returns the allowed changes as ``{key: {"from": old, "to": new}}`` (recorded in run.json history).
    """
    changes = definition_changes(old_meta, new_meta)
    allowed = set(overrides)
    refused = {k: v for k, v in changes.items() if k not in allowed}
    if refused:
        raise MotorsynergyError(
            f"resuming would change what this run is: {format_changes(refused)}",
            where=where,
            fix="resume with the options the run was started with; to change a value mid-run on purpose, "
            "add --override KEY=VALUE (e.g. --override lr=1e-4; recorded in run.json), or start a new "
            "--experiment")
    return {k: {"from": v[0], "to": v[1]} for k, v in changes.items()}


def format_changes(changes: Mapping[str, tuple[Any, Any]]) -> str:
    """``env_kwargs.w: 0.1 -> 5.0; train.batch_size: 256 -> 128``."""
    return "; ".join(f"{k}: {v[0]!r} -> {v[1]!r}".replace("'(unset)'", _UNSET) for k, v in changes.items())


def _parse_value(text: str) -> Any:
    try:
        return json.loads(text)
    except json.JSONDecodeError:
        return text


def apply_overrides(config: Any, items: Iterable[str]) -> Any:
    """Apply ``KEY=VALUE`` overrides to a ``TrainConfig``; record the dotted keys in ``config.overrides``.

    Keys: ``lr`` (every learning rate of the algorithm), a field of the algorithm's config
    (``actor_lr``, ``gamma``, ``tau``, ...; not ``hidden``), ``env_kwargs.<name>``, or one of
    ``batch_size``, ``epoch_length``, ``eval_episodes``, ``warmup_steps``, ``updates_per_call``. VALUE is JSON
    (``1e-4``, ``true``, ``"text"``) or a bare string.
    """
    from motorsynergy.rl.registry import get_algorithm, learning_rate_fields

    algorithm = get_algorithm(config.algo)
    algo_config = config.algo_config if config.algo_config is not None else algorithm.config_type()
    algo_fields = {f.name for f in dataclasses.fields(algo_config)}
    algo_changes: dict[str, Any] = {}
    train_changes: dict[str, Any] = {}
    env_kwargs = dict(config.env_kwargs)
    keys: list[str] = list(config.overrides)
    for item in items:
        key, sep, text = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise MotorsynergyError(f"expected KEY=VALUE, got {item!r}", where="--override",
                                    fix="e.g. --override lr=1e-4")
        value = _parse_value(text)
        if key == "lr":
            names = list(learning_rate_fields(algorithm.config_type, config.algo, "--override lr"))
            algo_changes.update(dict.fromkeys(names, value))
            keys += [f"algo_config.{n}" for n in names]
        elif key.startswith("env_kwargs."):
            env_kwargs[key[len("env_kwargs."):]] = value
            keys.append(key)
        elif key in _TRAIN_FIELDS:
            train_changes[key] = value
            keys.append(f"train.{key}")
        elif key in algo_fields and f"algo_config.{key}" not in FIXED_KEYS:
            algo_changes[key] = value
            keys.append(f"algo_config.{key}")
        else:
            allowed = ["lr", "env_kwargs.<name>", *_TRAIN_FIELDS,
                       *sorted(algo_fields - {"hidden", "warmup_steps"})]
            raise MotorsynergyError(
                f"{key!r} cannot be overridden" + (" (it fixes array shapes)" if key in ("hidden", "buffer_size")
                                                  else ""),
                where="--override", fix=f"use one of {allowed}, or start a new --experiment")
    if "warmup_steps" in train_changes:
        algo_changes["warmup_steps"] = train_changes["warmup_steps"]
    try:
        algo_config = dataclasses.replace(algo_config, **algo_changes)
        return dataclasses.replace(config, algo_config=algo_config, env_kwargs=env_kwargs,
                                   overrides=tuple(dict.fromkeys(keys)), **train_changes)
    except (TypeError, ValueError) as exc:
        if isinstance(exc, MotorsynergyError):
            raise
        raise MotorsynergyError(f"bad override value ({exc})", where="--override",
                                fix="give a value of the field's type, e.g. --override lr=1e-4") from exc


def _bad_values(value: Any, path: str) -> Iterable[str]:
    if isinstance(value, float) and not math.isfinite(value):
        yield f"{path}={value}"
    elif isinstance(value, Mapping):
        for k, v in value.items():
            yield from _bad_values(v, f"{path}.{k}")
    elif isinstance(value, (list, tuple)):
        for i, v in enumerate(value):
            yield from _bad_values(v, f"{path}[{i}]")


def check_env_kwargs(env_id: str, env_kwargs: Mapping[str, Any], make_env: Any) -> Any:
    """Make one env with ``env_kwargs``, reset and step it once; refuse what breaks it or is not finite.

    Returns the env made (the caller closes it; training uses fresh envs). Non-finite numbers
    (``NaN``, ``Infinity``: JSON accepts both) are refused up front; a ``TypeError``/``ValueError``
    from the env's constructor, reset or first step (a string where a weight belongs) becomes one
    clear error, and so does a non-finite first reward.
    """
    fix = "pass numbers of the right type, e.g. --env-kwargs '{\"ctrl_cost_weight\": 0.1}'"
    bad = list(_bad_values(dict(env_kwargs), "env_kwargs"))
    if bad:
        raise MotorsynergyError(f"non-finite env kwargs: {', '.join(bad)}", where="--env-kwargs", fix=fix)
    try:
        env = make_env(env_id, dict(env_kwargs))
        env.reset(seed=0)
        _, reward, *_ = env.step(env.action_space.sample() * 0)
        reward = float(reward)
    except MotorsynergyError:
        raise
    except (TypeError, ValueError, AttributeError, KeyError) as exc:
        raise MotorsynergyError(f"env {env_id!r} rejects env kwargs {dict(env_kwargs)} "
                                f"({type(exc).__name__}: {exc})", where="--env-kwargs", fix=fix) from exc
    if not math.isfinite(reward):
        raise MotorsynergyError(f"env {env_id!r} with env kwargs {dict(env_kwargs)} gives reward {reward}",
                                where="--env-kwargs", fix=fix)
    return env
