"""Reward terms: each summand of a task's reward declared once, with whether it counts in the papers' P.

A family's step computes the raw quantity of each of its terms (a speed, a squared action, a distance,
the energy) and hands the list to :func:`sum_terms`, which

* weighs each: ``value = sign * env.<weight> * raw`` (a term without a weight keyword is its raw value,
  e.g. a constant survival bonus or an already clipped cost);
* sums them in the listed order: ``P = t_1 + t_2 + ...`` over the terms that count in the performance
  (the papers' ``ori_reward``), then ``reward = P + the others`` (energy, minimum effort) -- the same
  order, hence the same floating-point numbers, as the formulas of docs/bodies.md;
* writes every term's key into ``info`` (a declared term is always present), with ``ori_reward``.

The energy term exists once, :data:`ENERGY`: ``reward_energy = -energy_weight * energy`` and never in P.

A new term is one module plus one registration line (docs/bodies.md, 'A reward term'): a :class:`RewardTerm`
with its own ``raw`` function of one step (the env after the step, the applied action, the joint
displacements), registered with :func:`register_term` for every family or some. Its weight becomes a keyword
of those families (default ``default_weight``, 0: off), settable per id, per ``make`` call and by ``--set``;
:func:`sum_terms` adds it after the family's own terms, into P or not as declared, and writes its key into
``info``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from motorsynergy import infokeys as keys

__all__ = ["CONTACT", "CTRL", "DIST", "ENERGY", "FORWARD", "GAIT", "LEVEL", "MIN_EFFORT", "SHOULDER", "SURVIVE",
           "WRIST", "RewardTerm", "added_term_keys", "added_terms", "register_term", "sum_terms",
           "unregister_term"]


@dataclass(frozen=True)
class RewardTerm:
    """One summand of the reward (module docstring)."""

    key: str
    """Its ``info`` key (``reward_<name>``, :mod:`motorsynergy.infokeys`)."""
    weight: str | None
    """The env attribute (constructor keyword) holding its weight; ``None``: the raw value is the term."""
    sign: float = -1.0
    """``-1`` for a cost, ``+1`` for a reward."""
    in_performance: bool = True
    """Whether it counts in the performance P (``ori_reward``); energy and minimum effort do not."""
    raw: Callable[[Any, np.ndarray, np.ndarray], float] | None = None
    """An added term's raw quantity of one step, ``raw(env, applied, dtheta)``: the env after the step, the
    (nu,) applied action and the (nu,) joint displacements Δθ. ``None`` for the built-in terms (their family
    computes them)."""
    default_weight: float = 0.0
    """An added term's weight when none is given (0: the term is 0 and changes no reward)."""

    def value(self, env: Any, raw: float) -> float:
        """``sign * weight * raw`` (bit-equal to ``-w * raw`` for a cost), or ``raw`` without a weight."""
        if self.weight is None:
            return raw
        return self.sign * getattr(env, self.weight) * raw


FORWARD = RewardTerm(keys.REWARD_FORWARD, "forward_reward_weight", +1.0)
CTRL = RewardTerm(keys.REWARD_CTRL, "ctrl_cost_weight")
CONTACT = RewardTerm(keys.REWARD_CONTACT, "contact_cost_weight")
GAIT = RewardTerm(keys.REWARD_GAIT, "soft_gait_penalty_weight")
DIST = RewardTerm(keys.REWARD_DIST, "distance_reward_weight")
LEVEL = RewardTerm(keys.REWARD_LEVEL, "horizontal_penalty_weight")
SHOULDER = RewardTerm(keys.REWARD_SHOULDER, "shoulder_cost_weight")
WRIST = RewardTerm(keys.REWARD_WRIST, "wrist_cost_weight")
SURVIVE = RewardTerm(keys.REWARD_SURVIVE, None)
MIN_EFFORT = RewardTerm(keys.REWARD_MIN_EFFORT, "min_effort_weight", in_performance=False)
ENERGY = RewardTerm(keys.REWARD_ENERGY, "energy_weight", in_performance=False)
"""The energy term, once for every family: ``-energy_weight * energy``, not in P."""


#: Terms added with :func:`register_term`: key -> (term, the family classes it applies to; ``None``: all).
_ADDED: dict[str, tuple[RewardTerm, tuple[type, ...] | None]] = {}


def register_term(term: RewardTerm, *, families: Sequence[type] | None = None) -> RewardTerm:
    """Add ``term`` to every family (or to ``families``, task classes such as ``CheetahEnv``), for the envs
    built from now on; a key twice, or a term without ``raw`` or weight keyword, is an error."""
    from motorsynergy.errors import MotorsynergyError

    if term.raw is None or term.weight is None:
        raise MotorsynergyError(f"term {term.key!r} needs a raw function and a weight keyword",
                                where="register_term",
                                fix="RewardTerm(key, 'my_weight', raw=lambda env, a, d: ...)")
    if term.key in _ADDED or any(t.weight == term.weight for t, _ in _ADDED.values()):
        raise MotorsynergyError(f"term {term.key!r} (or its weight {term.weight!r}) is already registered",
                                where="register_term", fix="pick another key and weight name, or unregister_term")
    _ADDED[term.key] = (term, None if families is None else tuple(families))
    return term


def unregister_term(key: str) -> None:
    """Remove an added term (envs built before keep it)."""
    _ADDED.pop(key, None)


def added_term_keys() -> tuple[str, ...]:
    """The keys of every term added with :func:`register_term` in this process (a fresh process has none)."""
    return tuple(_ADDED)


def added_terms(family: type) -> tuple[RewardTerm, ...]:
    """The added terms that apply to the task class ``family``, in registration order."""
    return tuple(t for t, only in _ADDED.values() if only is None or issubclass(family, only))


def sum_terms(env: Any, raws: Sequence[tuple[RewardTerm, float]], info: dict[str, Any]) -> float:
    """The reward of one step from ``(term, raw)`` pairs; writes each term and ``ori_reward`` into ``info``.

    P is summed first, in order, over the terms in P; the reward adds the other terms to it, in order. The
    env's added terms (:func:`register_term`) follow the family's, computed from the step the env recorded.
    """
    p_value: float | None = None
    extra: list[float] = []
    added = getattr(env, "added_terms", ())
    if added:
        applied, dtheta = env.last_step
        raws = [*raws, *((term, float(term.raw(env, applied, dtheta))) for term in added)]  # type: ignore[misc]
    for term, raw in raws:
        value = term.value(env, raw)
        info[term.key] = value
        if term.in_performance:
            p_value = value if p_value is None else p_value + value
        else:
            extra.append(value)
    reward = 0.0 if p_value is None else p_value
    info[keys.ORI_REWARD] = reward
    for value in extra:
        reward = reward + value
    return reward
