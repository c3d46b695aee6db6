"""The names of the per-step ``info`` terms, defined once (the tasks write them, rl and rollouts read them).

The contract (docs/architecture.md): every step's info of a motorsynergy task holds :data:`ORI_REWARD`,
:data:`ENERGY`, :data:`APPLIED_ACTION` and the family's pure term; the reward terms are the weighted, signed
summands of the reward (``reward_*``). Keys that the reference named differently are listed in docs/bodies.md,
'Deliberate deviations from the reference'.
"""

from __future__ import annotations

__all__ = [
    "APPLIED_ACTION",
    "COST_OF_TRANSPORT",
    "DISTANCE",
    "ENERGY",
    "ENERGY_WORK",
    "FORWARD_TERM",
    "FORWARD_VELOCITY",
    "ORI_REWARD",
    "PURE_DIST",
    "REWARD_CONTACT",
    "REWARD_CTRL",
    "REWARD_DIST",
    "REWARD_ENERGY",
    "REWARD_FORWARD",
    "REWARD_GAIT",
    "REWARD_LEVEL",
    "REWARD_MIN_EFFORT",
    "REWARD_SHOULDER",
    "REWARD_SURVIVE",
    "REWARD_WRIST",
    "ROOT_X_VELOCITY",
    "X_POSITION",
    "Z_TARGET",
    "Z_TORSO",
]

# ---------------------------------------------------------------------------------- the contract's terms
ORI_REWARD = "ori_reward"
"""The reward without the energy penalty: the papers' P term, summed per episode."""
ENERGY = "energy"
r"""The papers' energy proxy :math:`\sum_i |a_i||\Delta\theta_i|` (squat: :math:`\sum_i \Delta\theta_i^2`)."""
APPLIED_ACTION = "applied_action"
"""The (nu,) action the body received, after clipping and gait coupling (a vector, not a scalar term)."""

# ------------------------------------------------------------------------------ the pure task terms
REWARD_FORWARD = "reward_forward"
r"""Weighted forward term :math:`w_f\,\rho` of the run tasks (reference: ``reward_run``, ``reward_forward``)."""
PURE_DIST = "pure_dist"
"""Unweighted negative distance to the target of the tracking and squat tasks."""

# ------------------------------------------------------------------------------ other reward terms
REWARD_CTRL = "reward_ctrl"
REWARD_ENERGY = "reward_energy"
REWARD_CONTACT = "reward_contact"
REWARD_GAIT = "reward_gait"
REWARD_DIST = "reward_dist"
REWARD_LEVEL = "reward_level"
REWARD_SURVIVE = "reward_survive"
REWARD_SHOULDER = "reward_shoulder"
REWARD_WRIST = "reward_wrist"
REWARD_MIN_EFFORT = "reward_min_effort"

# ------------------------------------------------------------------------------------------ readings
FORWARD_TERM = "forward_term"
r""":math:`\rho`: the forward velocity, or :math:`-|v_x - v^*|` with a target speed (reference: ``x_velocity``)."""
FORWARD_VELOCITY = "forward_velocity"
"""The true forward velocity :math:`v_x` (m/s)."""
X_POSITION = "x_position"
ROOT_X_VELOCITY = "root_x_velocity"
r""":math:`\dot q_0`, the velocity of the root's x coordinate after the step (m/s), recorded by every body with
a root (the families that need ``root_x``): the papers' distance window sums it (docs/synergy.md,
'The analysis contract'). It equals the observation entry the reference read (``qvel[0]``) bit for bit."""
ENERGY_WORK = "energy_work"
r"""Mechanical work of the step, :math:`\sum_i |g_i||a_i \Delta\theta_i|` (J)."""
COST_OF_TRANSPORT = "cost_of_transport"
DISTANCE = "distance"
Z_TORSO = "z_torso"
Z_TARGET = "z_target"
