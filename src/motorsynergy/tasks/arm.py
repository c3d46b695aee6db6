"""Target tracking with the arms of Paper 2 (docs/reference.md, 'Vertical arm', '3-D arm')."""

from __future__ import annotations

import math
from typing import Any

import mujoco
import numpy as np

from motorsynergy import infokeys as keys
from motorsynergy.errors import MotorsynergyError
from motorsynergy.tasks import terms
from motorsynergy.tasks.base import BodyEnv, Reward
from motorsynergy.tasks.energy import energy_and_work
from motorsynergy.tasks.targets import (
    REAL_ARM_TARGET_BASE,
    VERTICAL_ARM_TARGET_BASE,
    real_arm_target,
    vertical_arm_target,
)

__all__ = ["TARGETS", "ArmEnv"]

#: Target trajectories: name -> (base before the first step, (3,) axes observed).
TARGETS = {"vertical": (VERTICAL_ARM_TARGET_BASE, (0, 2)), "ellipse": (REAL_ARM_TARGET_BASE, (0, 1, 2))}
# docs/reference.md, '3-D arm': the 3-D arm starts hanging straight down, e_flexion at -3.142/2
# (just beyond its -1.5 limit).
_REAL_ARM_INIT = {"e_flexion": -3.142 / 2}


class ArmEnv(BodyEnv):
    r"""Track a moving target with the fingertip of an arm.

    ## Description
    ``target="vertical"``: the vertical arm's target oscillates along a segment tilted 25°
    (:func:`~motorsynergy.tasks.targets.vertical_arm_target`); ``target="ellipse"``: the
    3-D arm's target runs a horizontal ellipse at z = 0.4 m
    (:func:`~motorsynergy.tasks.targets.real_arm_target`). Task time advances by dt per
    step; after a reset the target sits at its base until the first step. The reward is
    computed from the state *before* the step (fingertip and previous target), as in the
    reference.

    ## Action Space
    ``Box(-1, 1, (nu,), float32)`` in actuator order (``task_info.joint_names``).

    ## Observation Space
    ``[cos θ, sin θ, qvel, p_tip - p_target]`` with the target axes x, z (vertical: 3n + 2)
    or x, y, z (ellipse: 3n + 3), computed after the step with the new target.

    ## Rewards
    With d the fingertip–target distance before the step:

    .. math::
        r = \underbrace{-w_d\,d}_{\text{reward\_dist}}
            \underbrace{- w_c \textstyle\sum_i a_i^2}_{\text{reward\_ctrl}}
            \underbrace{- w_s \textstyle\sum_{s} a_s^2}_{\text{reward\_shoulder}}
            \underbrace{- w_w \textstyle\sum_{w} a_w^2}_{\text{reward\_wrist}}
            \underbrace{- w_m \textstyle\sum_i a_i^2}_{\text{reward\_min\_effort}}
            \underbrace{- w_E E_t}_{\text{reward\_energy}}

    Shoulder joints s are those named ``s_*``; wrist joints w are those after ``e_flexion``
    in actuator order (e_pronation, w_abduction, w_flexion). The vertical arm has only
    reward_ctrl, the 3-D arm only the shoulder/wrist/min-effort terms. ``ori_reward``
    leaves out reward_min_effort and reward_energy (as the reference, docs/reference.md, '3-D arm'). ``energy`` is
    :math:`\sum_i |a_i||\Delta\theta_i|`, ``pure_dist`` is :math:`-d` (the papers' pure
    term, reward_dist / 5). Also ``energy_work``, ``distance``, ``x_position`` (fingertip x)
    and ``applied_action``.

    ## Starting State
    qpos = init + U(-0.1, 0.1), qvel = U(-0.005, 0.005); init is 0 except the 3-D arm's
    e_flexion at -1.571 (hanging straight down).

    ## Episode End
    Never terminates; truncated at 1000 steps (20 s at dt = 0.02).

    ## Arguments
    body : str, default="vertical_arm" (other keywords go to the body)
    target : {"vertical", "ellipse"} or None, default=None (by body: vertical_arm → vertical, else ellipse)
    distance_reward_weight : float, default=5.0
    ctrl_cost_weight : float, default=0.05 on the vertical arm, else 0
    shoulder_cost_weight : float, default=1.0 on the 3-D arm, else 0
    wrist_cost_weight, min_effort_weight, energy_weight : float, default=0.0
    pcx, pcy : float, default=0.05, 0.0 (ellipse centre offset)
    reset_qvel_scale : float, default=0.005
    frame_skip : int, default=2

    ## Version History
    * RealArm7dof v0–v9 as the reference (docs/reference.md, '3-D arm'): v1/v2/v9/v3 move the ellipse (pcx),
      v4/v5 lower the gear.
    """

    pure_reward_key = keys.PURE_DIST
    camera_names = ("side",)
    default_body = "vertical_arm"
    default_frame_skip = 2
    requires = ("fingertip",)

    def _setup(
        self,
        *,
        target: str | None = None,
        distance_reward_weight: float = 5.0,
        ctrl_cost_weight: float | None = None,
        shoulder_cost_weight: float | None = None,
        wrist_cost_weight: float = 0.0,
        min_effort_weight: float = 0.0,
        pcx: float = 0.05,
        pcy: float = 0.0,
        reset_qvel_scale: float = 0.005,
    ) -> None:
        vertical = self.body_kind == "vertical_arm"
        self.target = target or ("vertical" if vertical else "ellipse")
        if self.target not in TARGETS:
            raise MotorsynergyError(
                f"unknown target {self.target!r}", where="target", fix=f"use one of {list(TARGETS)}"
            )
        m = self.model
        self._tip = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "fingertip")
        target_body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "target")
        self._mocap = int(m.body_mocapid[target_body]) if target_body >= 0 else -1
        self.distance_reward_weight = float(distance_reward_weight)
        self.ctrl_cost_weight = float(
            ctrl_cost_weight if ctrl_cost_weight is not None else (0.05 if vertical else 0.0)
        )
        self.shoulder_cost_weight = float(
            shoulder_cost_weight if shoulder_cost_weight is not None else (0.0 if vertical else 1.0)
        )
        self.wrist_cost_weight = float(wrist_cost_weight)
        self.min_effort_weight = float(min_effort_weight)
        self.pcx, self.pcy = float(pcx), float(pcy)
        self.reset_qvel_scale = float(reset_qvel_scale)
        self._segment_terms = not vertical  # the 3-D arm's shoulder/wrist split (docs/reference.md, '3-D arm')
        names = self.joint_names
        self._shoulder = np.array([i for i, n in enumerate(names) if n.startswith("s_")], dtype=np.intp)
        elbow = names.index("e_flexion") if "e_flexion" in names else len(names)
        self._wrist = np.arange(elbow + 1, len(names), dtype=np.intp)
        self._base, axes = TARGETS[self.target]
        self._axes = np.array(axes, dtype=np.intp)
        if self.body_kind == "real_arm":
            for name, value in _REAL_ARM_INIT.items():
                jid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)
                if jid >= 0:
                    self.init_qpos[m.jnt_qposadr[jid]] = value
        self._t = 0.0
        self._target = np.array(self._base, dtype=np.float64)
        self._distance = 0.0

    def fingertip_position(self) -> np.ndarray:
        """World position of the fingertip body's frame, as of the last kinematics pass."""
        return self.data.xpos[self._tip]

    def _target_at(self, t: float) -> np.ndarray:
        if self.target == "vertical":
            return vertical_arm_target(t)
        return real_arm_target(t, self.pcx, self.pcy)

    def _reset_state(self) -> None:
        s, v = self.reset_noise_scale, self.reset_qvel_scale
        self.data.qpos[:] = self.init_qpos + self.np_random.uniform(-s, s, self.model.nq)
        self.data.qvel[:] = self.init_qvel + self.np_random.uniform(-v, v, self.model.nv)

    def _after_reset(self) -> None:
        self._t = 0.0
        self._target = np.array(self._base, dtype=np.float64)
        if self._mocap >= 0:
            self.data.mocap_pos[self._mocap] = self._target

    def _reset_info(self) -> dict[str, Any]:
        return {keys.X_POSITION: float(self.fingertip_position()[0])}

    def _get_obs(self) -> np.ndarray:
        q = self.data.qpos
        delta = (self.fingertip_position() - self._target)[self._axes]
        return np.concatenate((np.cos(q), np.sin(q), self.data.qvel, delta))

    def _pre_step(self) -> None:
        # the reward uses the state before the step (docs/reference.md, 'Vertical arm')
        self._distance = math.dist(self.fingertip_position(), self._target)

    def _get_rew(self, action: np.ndarray, applied: np.ndarray, dtheta: np.ndarray) -> Reward:
        a = applied
        distance = self._distance
        mujoco.mj_kinematics(self.model, self.data)  # fingertip of the new state, for the observation
        sq = a * a
        energy, work = energy_and_work(a, dtheta, self._abs_gear)
        info: dict[str, Any] = {keys.X_POSITION: float(self.fingertip_position()[0]), keys.DISTANCE: distance,
                                keys.PURE_DIST: -distance}  # fmt: skip
        # the reward terms (tasks/terms.py): P = dist + (shoulder + wrist | ctrl); then min effort and energy
        raws = [(terms.DIST, distance)]
        if self._segment_terms:
            raws += [(terms.SHOULDER, float(sq[self._shoulder].sum())),
                     (terms.WRIST, float(sq[self._wrist].sum()))]
        else:
            raws.append((terms.CTRL, float(sq.sum())))
        raws += [(terms.MIN_EFFORT, float(sq.sum())), (terms.ENERGY, energy)]
        reward = terms.sum_terms(self, raws, info)
        info[keys.ENERGY] = energy
        info[keys.ENERGY_WORK] = work
        return reward, info

    def _post_step(self) -> None:
        self._t += self.dt
        self._target = self._target_at(self._t)
        if self._mocap >= 0:
            self.data.mocap_pos[self._mocap] = self._target
