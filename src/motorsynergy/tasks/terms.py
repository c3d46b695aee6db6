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
A new term for every family is one :class:`RewardTerm` and one raw value per family.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from motorsynergy import infokeys as keys

__all__ = ["CONTACT", "CTRL", "DIST", "ENERGY", "FORWARD", "GAIT", "LEVEL", "MIN_EFFORT", "SHOULDER", "SURVIVE",
           "WRIST", "RewardTerm", "sum_terms"]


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


def sum_terms(env: Any, raws: Sequence[tuple[RewardTerm, float]], info: dict[str, Any]) -> float:
    """The reward of one step from ``(term, raw)`` pairs; writes each term and ``ori_reward`` into ``info``.

    P is summed first, in order, over the terms in P; the reward adds the other terms to it, in order.
    """
    p_value: float | None = None
    extra: list[float] = []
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
