"""Squat task on the HalfCheetah chain (Paper 2, docs/reference.md, 'Squat task'): follow a toggling torso
height."""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np

from motorsynergy import infokeys as keys
from motorsynergy.tasks import terms
from motorsynergy.tasks.base import BodyEnv, Reward, add_marker
from motorsynergy.tasks.energy import energy_squat, mechanical_work

__all__ = ["SquatEnv"]

_UNHEALTHY_PENALTY = 5.0  # subtracted per step while the head leaves the healthy band (no termination)


class SquatEnv(BodyEnv):
    r"""Raise and lower the torso of a planar cheetah to a target height that toggles.

    ## Description
    The target height starts at 0.25 m and toggles 0.25 ↔ 0.70 every 75 steps (13 toggles
    per 1000 steps). The reward uses the target from before a toggle; the observation
    the target after it.

    ## Action Space
    ``Box(-1, 1, (nu,), float32)`` in actuator order (``task_info.joint_names``).

    ## Observation Space
    ``[qpos[1:], qvel, R_torso[2, :], z_torso - z_target]``: 13 / 17 / 21 for 2 / 4 / 6 joints.
    ``R_torso`` is the rotation of the torso capsule geom; its third row is (cos φ, 0, sin φ).
    As in the reference, the row is left out when ``horizontal_penalty_weight == 0`` (3 fewer entries).

    ## Rewards
    .. math::
        r = \underbrace{-w_d |z_{torso} - z_{tgt}|}_{\text{reward\_dist}}
            \underbrace{- w_c \textstyle\sum a_i^2}_{\text{reward\_ctrl}}
            \underbrace{- w_h\,h}_{\text{reward\_level}}
            \underbrace{- 5\,[z_{head} \notin [0.2, 1]]}_{\text{reward\_survive}}
            \underbrace{- w_E \textstyle\sum_i \Delta\theta_i^2}_{\text{reward\_energy}}

    with :math:`h = |1 - \sum_k R_{2k}| = |1 - \cos φ - \sin φ|`. ``energy`` is
    :math:`\sum_i \Delta\theta_i^2` (the papers' "EnergyAlt"), ``pure_dist`` is
    :math:`-|z_{torso} - z_{tgt}|` (the papers' pure term), ``ori_reward`` = r + w_E·energy.
    Also ``energy_work`` (J), ``z_torso``, ``z_target``, ``x_position``, ``applied_action``.

    ## Starting State
    qpos0 + U(-0.1, 0.1), qvel = 0.1·N(0, 1); step counter 0, target 0.25 m.

    ## Episode End
    Never terminates; truncated at 1000 steps.

    ## Arguments
    body : str, default="half_cheetah" (other keywords go to the body)
    distance_reward_weight : float, default=5.0  (:math:`w_d`)
    ctrl_cost_weight : float, default=0.25  (:math:`w_c`)
    horizontal_penalty_weight : float, default=0.1  (:math:`w_h`)
    energy_weight : float, default=0.0  (:math:`w_E`; 1.5 in the EnergyAlt tasks)
    target_heights : (float, float), default=(0.25, 0.7)
    toggle_every : int, default=75
    healthy_z_range : (float, float), default=(0.2, 1.0)  (head geom centre)

    ## Version History
    * v0: the reference tasks (docs/reference.md, 'Squat task').
    """

    pure_reward_key = keys.PURE_DIST
    default_body = "half_cheetah"
    default_frame_skip = 5
    requires = ("root_x", "torso")
    #: The visual target of the reference's squat models: a marker at this height (it has no physics).
    marker_height = 0.33

    def _edit_body(self, spec: mujoco.MjSpec) -> None:
        add_marker(spec, (0.0, 0.0, self.marker_height), (0.05, 0.05, 0.05))

    def _setup(
        self,
        *,
        distance_reward_weight: float = 5.0,
        ctrl_cost_weight: float = 0.25,
        horizontal_penalty_weight: float = 0.1,
        target_heights: tuple[float, float] = (0.25, 0.7),
        toggle_every: int = 75,
        healthy_z_range: tuple[float, float] = (0.2, 1.0),
    ) -> None:
        m = self.model
        self._torso_body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "torso")
        self._torso_geom = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "torso")
        self._head_geom = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "head")
        target_body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "target")
        self._mocap = int(m.body_mocapid[target_body]) if target_body >= 0 else -1
        self.distance_reward_weight = float(distance_reward_weight)
        self.ctrl_cost_weight = float(ctrl_cost_weight)
        self.horizontal_penalty_weight = float(horizontal_penalty_weight)
        self.target_heights = (float(target_heights[0]), float(target_heights[1]))
        self.toggle_every = int(toggle_every)
        self.healthy_z_range = (float(healthy_z_range[0]), float(healthy_z_range[1]))
        self._steps = 0
        self._z_target = self.target_heights[0]

    def torso_height(self) -> float:
        """z of the torso body's frame, as of the last kinematics pass."""
        return float(self.data.xpos[self._torso_body, 2])

    def _after_reset(self) -> None:
        self._steps = 0
        self._z_target = self.target_heights[0]
        self._show_target()

    def _show_target(self) -> None:
        if self._mocap >= 0:
            self.data.mocap_pos[self._mocap] = (self.data.qpos[0], 0.0, self._z_target)

    def _reset_info(self) -> dict[str, Any]:
        return {keys.X_POSITION: self.forward_position(), keys.Z_TORSO: self.torso_height(),
                keys.Z_TARGET: self._z_target}  # fmt: skip

    def _get_obs(self) -> np.ndarray:
        d = self.data
        dz = [d.xpos[self._torso_body, 2] - self._z_target]
        if self.horizontal_penalty_weight == 0.0:  # the reference left the torso row out without its penalty
            return np.concatenate((d.qpos[1:], d.qvel, dz))
        return np.concatenate((d.qpos[1:], d.qvel, d.geom_xmat[self._torso_geom, 6:9], dz))

    def _get_rew(self, action: np.ndarray, applied: np.ndarray, dtheta: np.ndarray) -> Reward:
        a = applied
        d = self.data
        mujoco.mj_kinematics(self.model, d)  # positions of the new state (mj_step leaves them one substep old)
        z_torso = self.torso_height()
        row = d.geom_xmat[self._torso_geom, 6:9]
        h = abs(1.0 - float(row.sum()))
        z_head = float(d.geom_xpos[self._head_geom, 2])
        distance = abs(z_torso - self._z_target)  # target from before the toggle
        healthy = self.healthy_z_range[0] <= z_head <= self.healthy_z_range[1]

        survive = 0.0 if healthy else -_UNHEALTHY_PENALTY
        energy = energy_squat(dtheta)
        info = {keys.X_POSITION: self.forward_position(), keys.Z_TORSO: z_torso, keys.Z_TARGET: self._z_target,
                keys.PURE_DIST: -distance}
        # the reward terms (tasks/terms.py): P = dist + ctrl + level + survive, then energy
        raws = [(terms.DIST, distance), (terms.CTRL, float(a @ a)), (terms.LEVEL, h), (terms.SURVIVE, survive),
                (terms.ENERGY, energy)]
        reward = terms.sum_terms(self, raws, info)
        info[keys.ENERGY] = energy
        info[keys.ENERGY_WORK] = mechanical_work(self._gear, a, dtheta)
        return reward, info

    def _post_step(self) -> None:
        self._steps += 1
        if self._steps % self.toggle_every == 0:
            self._z_target = (
                self.target_heights[1] if self._z_target == self.target_heights[0] else self.target_heights[0]
            )
            self._show_target()
