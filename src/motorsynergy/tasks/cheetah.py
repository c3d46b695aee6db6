"""Run and target-speed tasks on planar bodies: HalfCheetah, FullCheetah, any user body.

One class, registered many times with different keyword arguments (variants are registry entries, not
subclasses): HalfCheetah with its energy weights and joint subsets (Paper 1, Paper 2), FullCheetah, and
FullCheetahHeavy with a target speed and a gait (Paper 3); docs/reference.md, 'Run task', 'FullCheetahHeavy and
gaits'.
"""

from __future__ import annotations

import collections
from typing import Any

import numpy as np

from motorsynergy import infokeys as keys
from motorsynergy.errors import MotorsynergyError
from motorsynergy.tasks import terms
from motorsynergy.tasks.base import BodyEnv, Reward
from motorsynergy.tasks.energy import cost_of_transport, energy_and_work
from motorsynergy.tasks.gait import GAITS, HARD_GAITS, couple, soft_gait_residual

__all__ = ["CheetahEnv"]


class CheetahEnv(BodyEnv):
    r"""Run forward (or at a target speed) with a planar body.

    ## Description
    The body's first root coordinate ``qpos[0]`` is its forward position x (rootx of the
    cheetahs; the body must have one, ``requires = ("root_x",)``). The reward is the forward
    velocity minus a control cost, optionally minus
    the papers' energy term; for speed tasks the velocity term becomes :math:`-|v_x - v^*|`.
    On 12-joint FullCheetah bodies a gait coupling can overwrite the right legs' actions
    (Paper 3 "Symloss", which is not a loss: docs/reference.md, 'FullCheetahHeavy and gaits').

    ## Action Space
    ``Box(-1, 1, (nu,), float32)``, one normalised motor command per actuated joint in
    actuator order (``task_info.joint_names``); torque = gear·a. Values outside [-1, 1]
    are clipped. The joint table of any id: ``motorsynergy envs --describe ID``.

    ## Observation Space
    ``[qpos[1:], qvel]`` (rootx excluded): 17 for HalfCheetah, 29 for FullCheetah, nq - 1 + nv in general.

    ## Rewards
    With the applied action :math:`a` (clipped, coupled), :math:`v_x = \Delta x / dt`:

    .. math::
        r = \underbrace{w_f\,\rho}_{\text{reward\_forward}}
            \underbrace{- w_c \textstyle\sum_i a_i^2}_{\text{reward\_ctrl}}
            \underbrace{- w_k \textstyle\sum \mathrm{clip}(f_{ext}, -1, 1)^2}_{\text{reward\_contact}}
            \underbrace{- w_g\,|g(a) - T|}_{\text{reward\_gait}}
            \underbrace{- w_E\,E_t}_{\text{reward\_energy}},
        \qquad \rho = v_x \text{ or } -|v_x - v^*|

    with :math:`E_t = \sum_i |a_i||\Delta\theta_i|` (``energy``). ``ori_reward`` is
    :math:`r + w_E E_t`, the papers' P term. reward_contact and reward_gait appear
    for FullCheetah bodies and when their weights are non-zero.

    Info also holds ``x_position``, ``forward_term`` (:math:`\rho`, the reference's ``x_velocity``: in speed tasks
    it is :math:`-|v_x - v^*|`, docs/reference.md, 'FullCheetahHeavy and gaits'), ``forward_velocity`` (the true
    :math:`v_x`), ``energy_work`` (:math:`\sum_i |g_i a_i \Delta\theta_i|`, J),
    ``cost_of_transport`` (work since reset / (m g |x - x_0|)), ``applied_action``.

    ## Starting State
    qpos = qpos0 + U(-0.1, 0.1) on every coordinate (rootx included), qvel = 0.1·N(0, 1).

    ## Episode End
    Never terminates; truncated at 1000 steps (50 s at dt = 0.05).

    ## Arguments
    body : str, default="half_cheetah"
        Body of :mod:`motorsynergy.bodies`; other keyword arguments not listed here go to it
        (``joints``, ``mass_scale``, ``heavy``, ``damping``, ``path``, ...).
    forward_reward_weight : float, default=1.0
        :math:`w_f`.
    ctrl_cost_weight : float, default=0.1
        :math:`w_c`.
    energy_weight : float, default=0.0
        :math:`w_E` (the reference ``energy_weights``).
    target_speed : float or None, default=None
        :math:`v^*` in m/s; None (or 0, as in the reference) runs as fast as possible.
    gait : {"gallop", "trot", "trotv2", "gallop2"} or None, default=None
        Hard coupling of the 12-D action (:func:`motorsynergy.tasks.gait.couple`), applied only
        when ``soft_gait_penalty_weight == 0``; "gallop" only when ``contact_cost_weight == 0``
        (both as in the reference, docs/reference.md, 'FullCheetahHeavy and gaits'). "gallop2" has no
        coupling, only the soft penalty with a target per girdle. ``task_info.gait`` is the coupling
        applied (None for the soft penalty and for a gallop skipped because of the contact cost).
    phase_delay : int, default=0
        Gallop only: the right legs copy the left action of ``phase_delay`` steps earlier (during the first
        ``phase_delay`` steps of an episode, the current left action).
    soft_gait_penalty_weight, soft_gait_target, soft_gait_target2 : float, default=0.0
        :math:`w_g`, :math:`T` (and :math:`T_2`, the front girdle's target of "gallop2") of the soft gait
        penalty (:func:`~motorsynergy.tasks.gait.soft_gait_residual`).
    contact_cost_weight : float, default=0.0
        :math:`w_k`.
    contact_forces : {"reference", "physical"}, default="reference"
        "reference": :math:`f_{ext} = 0` as in the papers' runs (docs/reference.md, 'Ant tasks');
        "physical": MuJoCo's forces.
    reset_noise_scale : float, default=0.1
    frame_skip : int, default=5

    ## Version History
    * v0 … v6 as the reference ids (docs/reference.md, 'Ids and episodes', 'FullCheetahHeavy and gaits'): the
      version of a FullCheetahHeavy id selects v*.
    """

    pure_reward_key = keys.REWARD_FORWARD
    default_body = "half_cheetah"
    default_frame_skip = 5
    requires = ("root_x",)

    def _setup(
        self,
        *,
        forward_reward_weight: float = 1.0,
        ctrl_cost_weight: float = 0.1,
        target_speed: float | None = None,
        gait: str | None = None,
        phase_delay: int = 0,
        soft_gait_penalty_weight: float = 0.0,
        soft_gait_target: float = 0.0,
        soft_gait_target2: float = 0.0,
        contact_cost_weight: float = 0.0,
    ) -> None:
        if gait is not None and gait not in GAITS:
            raise MotorsynergyError(f"unknown gait {gait!r}", where="gait", fix=f"use one of {GAITS} or None")
        if gait is not None and self._nu != 12:
            raise MotorsynergyError(
                f"gait coupling needs the 12 actuators of a FullCheetah body, this body has {self._nu}",
                where="gait",
                fix="use body='full_cheetah' or gait=None",
            )
        if int(phase_delay) < 0 or (phase_delay and gait != "gallop"):
            raise MotorsynergyError(
                f"phase_delay must be >= 0 and only goes with gait='gallop', got {phase_delay} with {gait!r}",
                where="phase_delay",
            )
        self.forward_reward_weight = float(forward_reward_weight)
        self.ctrl_cost_weight = float(ctrl_cost_weight)
        self.target_speed = None if not target_speed else float(target_speed)  # the reference: 0 means none
        self.gait = gait
        self.soft_gait_penalty_weight = float(soft_gait_penalty_weight)
        self.soft_gait_target = float(soft_gait_target)
        self.soft_gait_target2 = float(soft_gait_target2)
        self.contact_cost_weight = float(contact_cost_weight)
        # docs/reference.md, 'FullCheetahHeavy and gaits': the hard coupling runs only without the soft penalty,
        # and gallop only without contact cost.
        self._coupled = (
            gait in HARD_GAITS
            and self.soft_gait_penalty_weight == 0.0
            and not (gait == "gallop" and self.contact_cost_weight != 0.0)
        )
        self._soft_gait = gait is not None and self.soft_gait_penalty_weight != 0.0
        self.phase_delay = int(phase_delay)
        self._left_history: collections.deque[np.ndarray] = collections.deque(maxlen=max(self.phase_delay, 1))
        self._full_terms = (
            self._nu == 12 or self.contact_cost_weight != 0.0 or self.soft_gait_penalty_weight != 0.0
        )
        self._x_reset = 0.0
        self._work_sum = 0.0
        self._x_before = 0.0

    def _target_speed(self) -> float | None:
        return self.target_speed

    def _gait(self) -> str | None:
        return self.gait if self._coupled else None

    def _get_obs(self) -> np.ndarray:
        return np.concatenate((self.data.qpos[1:], self.data.qvel))

    def _after_reset(self) -> None:
        self._x_reset = self.forward_position()
        self._work_sum = 0.0
        # deviation (docs/bodies.md, 'Deliberate deviations from the reference'): the reference kept this history
        # across resets
        self._left_history.clear()

    def _reset_info(self) -> dict[str, Any]:
        return {keys.X_POSITION: self.forward_position()}

    def _couple(self, action: np.ndarray) -> np.ndarray:
        if not self._coupled:
            return action
        delayed = None
        if self.phase_delay:
            # The left action of phase_delay steps earlier; while the history is not yet full (the first
            # phase_delay steps of an episode), the current one, as the reference did.
            history = self._left_history
            delayed = history[0] if len(history) == self.phase_delay else action[0:6].copy()
            history.append(action[0:6].copy())
        return couple(action, self.gait, delayed)

    def _pre_step(self) -> None:
        self._x_before = self.forward_position()

    def _get_rew(self, action: np.ndarray, applied: np.ndarray, dtheta: np.ndarray) -> Reward:
        x_after = self.forward_position()
        velocity = (x_after - self._x_before) / self.dt
        run = velocity if self.target_speed is None else -abs(velocity - self.target_speed)

        # The reward terms (tasks/terms.py), summed in this order: P = forward + ctrl (+ contact + gait).
        energy, work = energy_and_work(applied, dtheta, self._abs_gear)
        self._work_sum += work
        info: dict[str, Any] = {keys.X_POSITION: x_after, keys.FORWARD_TERM: run, keys.FORWARD_VELOCITY: velocity}
        raws = [(terms.FORWARD, run), (terms.CTRL, float(applied @ applied))]
        if self._full_terms:
            contact = 0.0
            if self.contact_cost_weight != 0.0 and self._physical_contacts:
                f = self._contact_forces()
                contact = float((f * f).sum())
            gait_term = 0.0
            if self._soft_gait:
                gait_term = soft_gait_residual(action, self.gait, self.soft_gait_target, self.soft_gait_target2)
            raws += [(terms.CONTACT, contact), (terms.GAIT, gait_term)]
        reward = terms.sum_terms(self, [*raws, (terms.ENERGY, energy)], info)
        info[keys.ENERGY] = energy
        info[keys.ENERGY_WORK] = work
        info[keys.COST_OF_TRANSPORT] = cost_of_transport(
            self._work_sum, x_after - self._x_reset, self.total_mass, self.gravity
        )
        return reward, info
