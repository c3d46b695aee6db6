"""The algorithm registry: a new algorithm is one module plus one :func:`register` call.

Built-in algorithms are found automatically: every sub-package ``motorsynergy/rl/<name>/`` with an
``algorithm.py`` module is imported on the first lookup, and that module calls :func:`register`.
An algorithm defined elsewhere registers itself when its module is imported. :func:`config_types` is the
same discovery for the config dataclasses alone (``rl/<name>/config.py``, no JAX import): the command line
builds its ``--algo-config.FIELD`` flags from it, and ``--lr`` sets a config's ``learning_rates`` fields.

An :class:`Algorithm` bundles the factories the training loop, the checkpoints and
``load_policy`` need; everything else (losses, networks) stays inside the algorithm's own
package. See ``docs/algorithms.md`` for a worked example.
"""

from __future__ import annotations

import difflib
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from motorsynergy.errors import MotorsynergyError

__all__ = ["Algorithm", "algorithm_names", "config_types", "get_algorithm", "learning_rate_fields", "register",
           "unregister"]


@dataclass(frozen=True)
class Algorithm:
    """How to build, update and act with one learner.

    Every factory takes the algorithm's frozen config (which must have ``hidden``,
    ``warmup_steps`` and a ``from_dict`` classmethod) and the action dimension.
    """

    name: str
    config_type: type
    """The config dataclass; ``config_type()`` gives the defaults."""
    init_state: Callable[[Any, int, int, Any], Any]
    """``(config, obs_dim, act_dim, key) -> state``: a flax.struct pytree holding params, optimiser
    states, counters and the learner's key (field ``key``)."""
    make_update: Callable[[Any, int], Callable]
    """``(config, act_dim) -> update(state, batch, key) -> (state, metrics)``, pure and jittable."""
    make_explore: Callable[[Any, int], Callable]
    """``(config, act_dim) -> explore(state, obs, key) -> action``: the training-time action in [-1, 1]."""
    make_policy_apply: Callable[[Any, int], tuple[Callable, Any]]
    """``(config, act_dim) -> (apply(policy_params, obs) -> action, flax module)``: the deterministic policy."""
    policy_field: str = "policy_params"
    """Name of the state field holding the policy parameters (what ``load_policy`` reads)."""
    sparse_metrics: tuple[str, ...] = ()
    """Metrics that are NaN on steps which skip that part of the update (not an error)."""


_REGISTRY: dict[str, Algorithm] = {}


def register(algorithm: Algorithm) -> Algorithm:
    """Add ``algorithm`` under its name; registering a name twice is an error."""
    if algorithm.name in _REGISTRY and _REGISTRY[algorithm.name] is not algorithm:
        raise MotorsynergyError(f"algorithm {algorithm.name!r} is already registered", where="rl.registry",
                                fix="pick another name")
    _REGISTRY[algorithm.name] = algorithm
    return algorithm


def unregister(name: str) -> None:
    """Remove a registered algorithm (a built-in one comes back on the next lookup)."""
    _REGISTRY.pop(name, None)


def _builtin_packages() -> list[str]:
    """The algorithm sub-packages of ``motorsynergy.rl`` (every one but ``common``), by name."""
    import pkgutil

    import motorsynergy.rl as rl

    return sorted(info.name for info in pkgutil.iter_modules(rl.__path__) if info.ispkg and info.name != "common")


def _load_builtins() -> None:
    """Import ``motorsynergy.rl.<pkg>.algorithm`` for every sub-package that has one (no list to edit)."""
    import importlib
    import importlib.util

    for package in _builtin_packages():
        name = f"motorsynergy.rl.{package}.algorithm"
        if importlib.util.find_spec(name) is not None:
            importlib.import_module(name)


def config_types() -> dict[str, type]:
    """``{algorithm name: config dataclass}``: the built-in packages' ``config.py`` (each defines one dataclass
    whose name ends in ``Config``; read without importing JAX), then every registered algorithm's."""
    import dataclasses
    import importlib

    out: dict[str, type] = {}
    for package in _builtin_packages():
        try:
            module = importlib.import_module(f"motorsynergy.rl.{package}.config")
        except ModuleNotFoundError:
            continue
        for value in vars(module).values():
            if (isinstance(value, type) and dataclasses.is_dataclass(value) and value.__name__.endswith("Config")
                    and value.__module__ == module.__name__):
                out[package] = value
    out.update({name: algorithm.config_type for name, algorithm in _REGISTRY.items()})
    return out


def learning_rate_fields(config_type: type, algo: str, where: str) -> tuple[str, ...]:
    """The fields an ``lr`` setting sets: the config's ``learning_rates`` class attribute (every optimiser's
    rate); a config without one is refused, since ``lr`` would then change nothing."""
    rates = tuple(getattr(config_type, "learning_rates", ()))
    if not rates:
        raise MotorsynergyError(f"{where}: the config of {algo!r} declares no learning_rates", where=where,
                                fix="set each rate by its field name, or give the config class "
                                    "learning_rates: ClassVar[tuple[str, ...]] = (...)")
    return rates


def algorithm_names() -> list[str]:
    """Names of every registered algorithm."""
    _load_builtins()
    return sorted(_REGISTRY)


def get_algorithm(name: str) -> Algorithm:
    """The registered :class:`Algorithm` called ``name`` (an unknown name lists the valid ones)."""
    _load_builtins()
    if name not in _REGISTRY:
        close = difflib.get_close_matches(name, list(_REGISTRY), n=3)
        raise MotorsynergyError(f"unknown algorithm {name!r}; registered: {sorted(_REGISTRY)}", where="--algo",
                                fix=f"did you mean {close[0]!r}?" if close else "pick a registered algorithm")
    return _REGISTRY[name]
