"""Run and squat with the long-legged Ant of Paper 2 (docs/reference.md, 'Ant tasks')."""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np

from motorsynergy import infokeys as keys
from motorsynergy.errors import MotorsynergyError
from motorsynergy.tasks import terms
from motorsynergy.tasks.base import BodyEnv, Reward, add_marker
from motorsynergy.tasks.energy import cost_of_transport, energy_and_work

__all__ = ["AntEnv"]

#: The squat ant's contact term rewards the number of contacts (reference sign: +weight * count).
_CONTACT_COUNT = terms.RewardTerm(keys.REWARD_CONTACT, "contact_cost_weight", +1.0)
_UNHEALTHY_PENALTY = 5.0  # subtracted per step while the torso leaves the healthy band (no termination)


class AntEnv(BodyEnv):
    r"""Run forward (``task="run"``) or squat to a toggling 3-D target (``task="squat"``) with an Ant.

    ## Description
    Free-floating torso with four two-joint legs. Run: forward velocity of the torso.
    Squat ("FWT" target): the target starts at (x, y, high) above the torso, and every 75
    steps its height toggles between ``high`` and 0.3 m and its x, y are re-set to the
    torso's; the distance is 3-D, so horizontal drift counts. The reward uses the target
    from before a toggle, the observation the target after it.

    ## Action Space
    ``Box(-1, 1, (8,), float32)``: hip_1, ankle_1, …, hip_4, ankle_4 (``task_info.joint_names``).

    ## Observation Space
    Run: ``[qpos[2:], qvel, clip(cfrc_ext, -1, 1)]`` = 13 + 14 + 14·6 = 111. Squat: ``[qpos[2:], qvel,
    R_torso[2, :], clip(cfrc_ext, -1, 1), p_torso - p_target]`` = 123. With ``contact_forces="reference"`` (the
    default) the contact block is 0, as in the papers' runs (MuJoCo 2.0 never filled ``cfrc_ext``,
    docs/reference.md, 'Ant tasks'); "physical" uses MuJoCo's forces.

    ## Rewards
    Run:

    .. math::
        r = \underbrace{w_f v_x}_{\text{reward\_forward}}
            \underbrace{- w_c \textstyle\sum a^2}_{\text{reward\_ctrl}}
            \underbrace{- w_k \textstyle\sum \mathrm{clip}(f_{ext})^2}_{\text{reward\_contact}}
            \underbrace{- 5\,[z \notin Z]}_{\text{reward\_survive}}
            \underbrace{- w_E E_t}_{\text{reward\_energy}}

    Squat:

    .. math::
        r = \underbrace{-w_d \lVert p_{torso} - p_{tgt} \rVert}_{\text{reward\_dist}}
            \underbrace{- w_c \textstyle\sum a^2}_{\text{reward\_ctrl}}
            \underbrace{+ w_k N_{contact}}_{\text{reward\_contact}}
            \underbrace{- w_h\,h}_{\text{reward\_level}}
            \underbrace{- 5\,[z \notin Z]}_{\text{reward\_survive}}
            \underbrace{- w_E E_t}_{\text{reward\_energy}}

    :math:`N_{contact}` = number of non-zero entries of the clipped contact forces (added,
    as in the reference); :math:`h = |1 - \sum_k R_{2k}|` of the torso frame.
    ``ori_reward`` = r - reward_energy; ``energy`` = :math:`\sum_i |a_i||\Delta\theta_i|`;
    ``pure_dist`` = :math:`-\lVert p_{torso} - p_{tgt}\rVert` (squat); also ``x_position``,
    ``forward_velocity``, ``energy_work`` (:math:`\sum_i |g_i a_i \Delta\theta_i|`, J),
    ``cost_of_transport`` (run: work since reset / (m g |x - x_0|)), ``applied_action``.

    ## Starting State
    qpos0 + U(-0.1, 0.1) on all 15 coordinates (quaternion included, not renormalised, as the
    reference), qvel = 0.1·N(0, 1).

    ## Episode End
    Never terminates (the paper configuration); truncated at 1000 steps.

    ## Arguments
    body : str, default="long_ant"; task : {"run", "squat"}, default="run"
    forward_reward_weight : float, default=1.0 (run)
    distance_reward_weight : float, default=5.0 (squat)
    ctrl_cost_weight : float, default=0.5 (run) / 0.1 (squat)
    contact_cost_weight : float, default=5e-4 (run) / 0.005 (squat)
    horizontal_penalty_weight : float, default=1.0 (squat)
    target_heights : (float, float), default=(1.2, 0.3); toggle_every : int, default=75
    healthy_z_range : (float, float), default=(0.26, 1.5) (run) / (0.26, 2.0) (squat)
    energy_weight : float, default=0.0; contact_forces : {"reference", "physical"}

    ## Version History
    * v0: the reference AntRun / AntSquaT / AntSquaTRedundant tasks.
    """

    pure_reward_key = keys.REWARD_FORWARD
    default_body = "long_ant"
    default_frame_skip = 5
    requires = ("root_x", "free_root")
    #: The visual target of the reference's squat model: a marker at this height (it has no physics, but it
    #: is a body, so ``cfrc_ext`` and the squat observation have one row more).
    marker_height = 1.5

    def _edit_body(self, spec: mujoco.MjSpec) -> None:
        if self._squat_task:
            add_marker(spec, (0.0, 0.0, self.marker_height), (0.1, 0.0, 0.0))

    def __init__(self, body: str | None = None, *, task: str = "run", **params: Any) -> None:
        if task not in ("run", "squat"):
            raise MotorsynergyError(f"task must be 'run' or 'squat', got {task!r}", where="task")
        self._squat_task = task == "squat"  # needed by _edit_body, before the body compiles
        super().__init__(body, task=task, **params)

    def _setup(
        self,
        *,
        task: str = "run",
        forward_reward_weight: float = 1.0,
        distance_reward_weight: float = 5.0,
        ctrl_cost_weight: float | None = None,
        contact_cost_weight: float | None = None,
        horizontal_penalty_weight: float = 1.0,
        target_heights: tuple[float, float] = (1.2, 0.3),
        toggle_every: int = 75,
        healthy_z_range: tuple[float, float] | None = None,
    ) -> None:
        m = self.model
        squat = self._squat_task
        self.task = task
        self._squat = squat
        self.pure_reward_key = keys.PURE_DIST if squat else keys.REWARD_FORWARD
        self.forward_reward_weight = float(forward_reward_weight)
        self.distance_reward_weight = float(distance_reward_weight)
        self.ctrl_cost_weight = float(
            ctrl_cost_weight if ctrl_cost_weight is not None else (0.1 if squat else 0.5)
        )
        self.contact_cost_weight = float(
            contact_cost_weight if contact_cost_weight is not None else (0.005 if squat else 5e-4)
        )
        self.horizontal_penalty_weight = float(horizontal_penalty_weight)
        self.target_heights = (float(target_heights[0]), float(target_heights[1]))
        self.toggle_every = int(toggle_every)
        z_range = healthy_z_range if healthy_z_range is not None else ((0.26, 2.0) if squat else (0.26, 1.5))
        self.healthy_z_range = (float(z_range[0]), float(z_range[1]))
        self._torso = int(m.jnt_bodyid[0])
        target_body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "target")
        self._mocap = int(m.body_mocapid[target_body]) if target_body >= 0 else -1
        self._steps = 0
        self._target = np.zeros(3)
        self._x_reset = 0.0
        self._work_sum = 0.0
        self._x_before = 0.0

    def _after_reset(self) -> None:
        self._x_reset = self.forward_position()
        self._work_sum = 0.0
        self._steps = 0
        self._target = np.array([self.data.qpos[0], self.data.qpos[1], self.target_heights[0]])
        self._show_target()

    def _show_target(self) -> None:
        if self._mocap >= 0:
            self.data.mocap_pos[self._mocap] = self._target

    def _reset_info(self) -> dict[str, Any]:
        return {keys.X_POSITION: self.forward_position()}

    def _get_obs(self) -> np.ndarray:
        d = self.data
        forces = self._contact_forces()
        if self._squat:
            return np.concatenate(
                (d.qpos[2:], d.qvel, d.xmat[self._torso, 6:9], forces.ravel(), d.xpos[self._torso] - self._target)
            )
        return np.concatenate((d.qpos[2:], d.qvel, forces.ravel()))

    def _pre_step(self) -> None:
        self._x_before = self.forward_position()

    def _get_rew(self, action: np.ndarray, applied: np.ndarray, dtheta: np.ndarray) -> Reward:
        a = applied
        d = self.data
        x_after = self.forward_position()
        velocity = (x_after - self._x_before) / self.dt
        forces = self._contact_forces()
        z = self.root_height()
        healthy = self.healthy_z_range[0] <= z <= self.healthy_z_range[1]

        ctrl = float(a @ a)
        survive = 0.0 if healthy else -_UNHEALTHY_PENALTY
        energy, work = energy_and_work(a, dtheta, self._abs_gear)
        info: dict[str, Any] = {keys.X_POSITION: x_after, keys.FORWARD_VELOCITY: velocity}
        # the reward terms (tasks/terms.py), summed in this order, then energy
        if self._squat:
            mujoco.mj_kinematics(self.model, d)  # torso frame of the new state
            distance = float(np.linalg.norm(d.xpos[self._torso] - self._target))  # before the toggle
            h = abs(1.0 - float(d.xmat[self._torso, 6:9].sum()))
            info[keys.PURE_DIST] = -distance
            raws = [(terms.DIST, distance), (terms.CTRL, ctrl), (_CONTACT_COUNT, float(np.count_nonzero(forces))),
                    (terms.LEVEL, h), (terms.SURVIVE, survive)]
        else:
            raws = [(terms.FORWARD, velocity), (terms.CTRL, ctrl), (terms.CONTACT, float((forces * forces).sum())),
                    (terms.SURVIVE, survive)]
        reward = terms.sum_terms(self, [*raws, (terms.ENERGY, energy)], info)
        info[keys.ENERGY] = energy
        info[keys.ENERGY_WORK] = work
        if not self._squat:
            self._work_sum += work
            info[keys.COST_OF_TRANSPORT] = cost_of_transport(
                self._work_sum, x_after - self._x_reset, self.total_mass, self.gravity
            )
        return reward, info

    def _post_step(self) -> None:
        if self._squat:
            self._steps += 1
            if self._steps % self.toggle_every == 0:
                high, low = self.target_heights
                z_new = low if self._target[2] == high else high
                self._target = np.array([self.data.qpos[0], self.data.qpos[1], z_new])
                self._show_target()
