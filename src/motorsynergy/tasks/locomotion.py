r"""Gymnasium-v3 locomotion with termination: the reference's Walker2d, Ant and Humanoid ids (docs/reference.md,
'Other reference ids').

The reference copied gym's v3 classes for these bodies and added the energy term; no task table entry ever set
their weights, so every "Energy" id among them ran with energy weight 0. One class covers the three: forward
velocity plus a healthy reward, minus control and contact costs, ending the episode when the body leaves its
healthy range. What differs between the bodies (observation layout, healthy checks, velocity source, reset noise,
weights) is keyword arguments, set per id in :mod:`motorsynergy.tasks.ids`.
"""

from __future__ import annotations

import math
from typing import Any

import mujoco
import numpy as np

from motorsynergy import infokeys as keys
from motorsynergy.errors import MotorsynergyError
from motorsynergy.tasks import terms
from motorsynergy.tasks.base import BodyEnv, Reward
from motorsynergy.tasks.energy import cost_of_transport, energy_and_work

__all__ = ["OBSERVATIONS", "LocomotionEnv"]

#: Observation layouts of gym's v3 classes (``observation=``).
OBSERVATIONS = ("planar", "contact", "humanoid")
_QVEL_CLIP = 10.0  # the planar walker's observation clips qvel to ±10

#: Gymnasium's clipped contact cost, -min(w * |f|², max): its value is computed in the step.
_CLIPPED_CONTACT = terms.RewardTerm(keys.REWARD_CONTACT, None)


class LocomotionEnv(BodyEnv):
    r"""Walk or run forward and stay healthy; the episode ends when the body falls (gym's v3 logic).

    ## Description
    A planar (Walker2d) or free-floating (Ant, Humanoid) body; ``qpos[0]`` is its forward position
    (``requires = ("root_x",)``). The height checked is ``qpos[1]`` for a planar root (rootz) and ``qpos[2]`` for a
    free root.

    ## Action Space
    ``Box(-1, 1, (nu,), float32)`` in actuator order (``task_info.joint_names``).

    ## Observation Space
    ``observation="planar"``: ``[qpos[1:], clip(qvel, -10, 10)]`` (Walker2d: 17). ``"contact"``: ``[qpos[2:], qvel,
    clip(cfrc_ext, -1, 1)]`` (Ant: 13 + 14 + 84 = 111). ``"humanoid"``: ``[qpos[2:], qvel, cinert, cvel,
    qfrc_actuator, cfrc_ext]`` (376). With ``contact_forces="reference"`` (the default) ``cfrc_ext`` is 0, as in
    the reference's runs (docs/reference.md, 'Ant tasks').

    ## Rewards
    With :math:`v_x = \Delta x / dt` (``velocity="root"``: x = qpos[0]; ``"mass_center"``: the x of the mass
    centre, Humanoid):

    .. math::
        r = \underbrace{w_f v_x}_{\text{reward\_forward}}
            \underbrace{+ R_h}_{\text{reward\_survive}}
            \underbrace{- w_c \textstyle\sum a^2}_{\text{reward\_ctrl}}
            \underbrace{- \min(w_k \textstyle\sum \mathrm{clip}(f_{ext}, -c, c)^2,\ K)}_{\text{reward\_contact}}
            \underbrace{- w_E E_t}_{\text{reward\_energy}}

    :math:`R_h` is ``healthy_reward`` while healthy, and always when the episode terminates on falling (gym's
    rule). ``ori_reward`` = r - reward_energy; ``energy`` = :math:`\sum_i |a_i||\Delta\theta_i|`; also
    ``x_position``, ``forward_velocity``, ``energy_work``, ``cost_of_transport``, ``applied_action``.

    ## Starting State
    qpos = qpos0 + U(-s, s); qvel = s·N(0, 1) (``reset_velocity="normal"``, Ant) or U(-s, s) (``"uniform"``,
    Walker2d and Humanoid), s = ``reset_noise_scale``.

    ## Episode End
    Terminates when unhealthy (``terminate_when_unhealthy``): the height leaves ``healthy_z_range`` (inclusive
    bounds), the pitch ``qpos[2]`` of a planar root leaves ``healthy_angle_range``, or the state is not finite;
    truncated at 1000 steps.

    ## Arguments
    body : str, default="walker2d"
    forward_reward_weight : float, default=1.0; ctrl_cost_weight : float, default=1e-3
    contact_cost_weight : float, default=0.0; contact_force_clip : float or None, default=1.0 (c);
    contact_cost_max : float or None, default=None (K)
    healthy_reward : float, default=1.0; terminate_when_unhealthy : bool, default=True
    healthy_z_range : (float, float), default=(0.8, 2.0); healthy_angle_range : (float, float) or None,
    default=None
    observation : {"planar", "contact", "humanoid"}, default="planar"; velocity : {"root", "mass_center"},
    default="root"; reset_velocity : {"normal", "uniform"}, default="uniform"
    energy_weight : float, default=0.0; reset_noise_scale, frame_skip : as every family

    ## Version History
    * v0: the reference's Walker2d-*, Ant-*, AntHeavy-Energy0 and Humanoid-* ids.
    """

    pure_reward_key = keys.REWARD_FORWARD
    default_body = "walker2d"
    default_frame_skip = 4
    requires = ("root_x",)

    def _setup(
        self,
        *,
        forward_reward_weight: float = 1.0,
        ctrl_cost_weight: float = 1e-3,
        contact_cost_weight: float = 0.0,
        contact_force_clip: float | None = 1.0,
        contact_cost_max: float | None = None,
        healthy_reward: float = 1.0,
        terminate_when_unhealthy: bool = True,
        healthy_z_range: tuple[float, float] = (0.8, 2.0),
        healthy_angle_range: tuple[float, float] | None = None,
        observation: str = "planar",
        velocity: str = "root",
        reset_velocity: str = "uniform",
    ) -> None:
        for name, value, options in (("observation", observation, OBSERVATIONS),
                                     ("velocity", velocity, ("root", "mass_center")),
                                     ("reset_velocity", reset_velocity, ("normal", "uniform"))):  # fmt: skip
            if value not in options:
                raise MotorsynergyError(f"{name} must be one of {options}, got {value!r}", where=name)
        m = self.model
        self._free = int(m.jnt_type[0]) == int(mujoco.mjtJoint.mjJNT_FREE)
        self.forward_reward_weight = float(forward_reward_weight)
        self.ctrl_cost_weight = float(ctrl_cost_weight)
        self.contact_cost_weight = float(contact_cost_weight)
        self.contact_force_clip = math.inf if contact_force_clip is None else float(contact_force_clip)
        self.contact_cost_max = math.inf if contact_cost_max is None else float(contact_cost_max)
        self.healthy_reward = float(healthy_reward)
        self.terminate_when_unhealthy = bool(terminate_when_unhealthy)
        self.healthy_z_range = (float(healthy_z_range[0]), float(healthy_z_range[1]))
        self.healthy_angle_range = None if healthy_angle_range is None else tuple(map(float, healthy_angle_range))
        self.observation = observation
        self.velocity = velocity
        self.reset_velocity = reset_velocity
        self._mass = m.body_mass[:, None] / m.body_mass.sum()
        self._x_before = 0.0
        self._x_reset = 0.0
        self._work_sum = 0.0
        self._fell = False

    # ------------------------------------------------------------------------------------------- readouts
    def height(self) -> float:
        """The checked height: rootz (``qpos[1]``) of a planar root, z of a free root (``qpos[2]``)."""
        return float(self.data.qpos[2 if self._free else 1])

    def mass_center_x(self) -> float:
        """x of the whole body's centre of mass (body centres ``xipos`` weighted by mass)."""
        return float((self._mass[:, 0] * self.data.xipos[:, 0]).sum())

    def is_healthy(self) -> bool:
        d = self.data
        if not (np.isfinite(d.qpos).all() and np.isfinite(d.qvel).all()):
            return False
        lo, hi = self.healthy_z_range
        if not lo <= self.height() <= hi:
            return False
        if self.healthy_angle_range is not None and not self._free:
            a_lo, a_hi = self.healthy_angle_range
            return a_lo <= float(d.qpos[2]) <= a_hi
        return True

    def _x(self) -> float:
        return self.mass_center_x() if self.velocity == "mass_center" else self.forward_position()

    def _external_forces(self) -> np.ndarray:
        """``cfrc_ext`` clipped to ±c (zero in "reference" mode)."""
        if not self._physical_contacts:
            return np.zeros((self.model.nbody, 6))
        return np.clip(self.data.cfrc_ext, -self.contact_force_clip, self.contact_force_clip)

    # ------------------------------------------------------------------------------------------- the task
    def _get_obs(self) -> np.ndarray:
        d = self.data
        if self.observation == "planar":
            return np.concatenate((d.qpos[1:], np.clip(d.qvel, -_QVEL_CLIP, _QVEL_CLIP)))
        if self.observation == "contact":
            return np.concatenate((d.qpos[2:], d.qvel, self._external_forces().ravel()))
        raw = d.cfrc_ext if self._physical_contacts else np.zeros((self.model.nbody, 6))
        return np.concatenate((d.qpos[2:], d.qvel, d.cinert.ravel(), d.cvel.ravel(), d.qfrc_actuator, raw.ravel()))

    def _reset_state(self) -> None:
        s = self.reset_noise_scale
        rng = self.np_random
        self.data.qpos[:] = self.init_qpos + rng.uniform(-s, s, self.model.nq)
        noise = s * rng.standard_normal(self.model.nv) if self.reset_velocity == "normal" else rng.uniform(
            -s, s, self.model.nv)
        self.data.qvel[:] = self.init_qvel + noise

    def _after_reset(self) -> None:
        self._x_reset = self._x()
        self._work_sum = 0.0
        self._fell = False

    def _reset_info(self) -> dict[str, Any]:
        return {keys.X_POSITION: self._x()}

    def _pre_step(self) -> None:
        self._x_before = self._x()

    def _get_rew(self, action: np.ndarray, applied: np.ndarray, dtheta: np.ndarray) -> Reward:
        if self.velocity == "mass_center":
            mujoco.mj_kinematics(self.model, self.data)  # body centres of the new state
        x_after = self._x()
        velocity = (x_after - self._x_before) / self.dt
        healthy = self.is_healthy()
        self._fell = self.terminate_when_unhealthy and not healthy
        f = self._external_forces()
        survive = self.healthy_reward if (healthy or self.terminate_when_unhealthy) else 0.0
        contact = -min(self.contact_cost_weight * float((f * f).sum()), self.contact_cost_max)  # clipped cost
        energy, work = energy_and_work(applied, dtheta, self._abs_gear)
        self._work_sum += work
        info: dict[str, Any] = {keys.X_POSITION: x_after, keys.FORWARD_VELOCITY: velocity}
        # the reward terms (tasks/terms.py): P = forward + survive + ctrl + contact, then energy
        raws = [(terms.FORWARD, velocity), (terms.SURVIVE, survive), (terms.CTRL, float(applied @ applied)),
                (_CLIPPED_CONTACT, contact), (terms.ENERGY, energy)]
        reward = terms.sum_terms(self, raws, info)
        info.update({
            keys.ENERGY: energy,
            keys.ENERGY_WORK: work,
            keys.COST_OF_TRANSPORT: cost_of_transport(
                self._work_sum, x_after - self._x_reset, self.total_mass, self.gravity
            ),
        })
        return reward, info

    def _terminated(self) -> bool:
        return self._fell
