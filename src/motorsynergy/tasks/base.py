"""The lean MuJoCo environment every task family builds on, and ``TaskInfo``.

Why not Gymnasium's ``MujocoEnv``: it loads models from files, and its step always calls ``mj_rnePostConstraint``
(which the reference runs did not have, docs/reference.md, 'Porting to current MuJoCo'). This base class takes a
compiled body from :mod:`motorsynergy.bodies`, checks once that the body has what the family needs
(:data:`REQUIREMENTS`), and owns the step: check the action, couple it, simulate, ask the family for its reward
terms (``_get_rew``) and its observation (``_get_obs``, the one place an observation is built).

A family subclasses :class:`BodyEnv` and writes only its own parts:

* ``_setup(self, *, <its task weights as keywords>)``: read the weights (every weight is a keyword with a
  default, so ``motorsynergy envs --describe`` and the parameter check can see it);
* ``_get_rew(self, action, applied, dtheta) -> (reward, reward_info)``;
* ``_get_obs(self)``; optionally ``_couple``, ``_pre_step``, ``_post_step``, ``_terminated``, ``_reset_state``,
  ``_after_reset``, ``_reset_info``, ``_edit_body``.

The keywords common to every family are declared once, in :meth:`BodyEnv.__init__`.

Impure edge: an environment owns a ``mujoco.MjData`` that ``step`` mutates.
"""

from __future__ import annotations

import inspect
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, ClassVar

import gymnasium as gym
import mujoco
import numpy as np

from motorsynergy import bodies
from motorsynergy.errors import MotorsynergyError, closest_names
from motorsynergy.infokeys import APPLIED_ACTION, ROOT_X_VELOCITY
from motorsynergy.tasks import terms

__all__ = ["CONTACT_FORCES", "REQUIREMENTS", "BodyEnv", "Reward", "TaskInfo", "add_marker"]

#: What ``_get_rew`` returns: the reward and its info terms (Gymnasium's ``_get_rew`` shape).
Reward = tuple[float, dict[str, Any]]

#: How ``cfrc_ext`` (external contact forces on each body) is obtained.
#: "reference": always zero, as under MuJoCo 2.0 + mujoco-py in the papers' runs (docs/reference.md, 'Ant tasks');
#: "physical": computed with ``mj_rnePostConstraint`` after every step (Gymnasium's behaviour).
CONTACT_FORCES = ("reference", "physical")


@dataclass(frozen=True)
class TaskInfo:
    """What the other layers need to know about an environment (``env.unwrapped.task_info``)."""

    env_id: str
    """The id given to :func:`motorsynergy.tasks.make` (registered id or family name)."""
    body: str
    """Body name of :data:`motorsynergy.bodies.BODIES` (for ``xml``: the file path)."""
    joint_names: tuple[str, ...]
    """Actuated joints in actuator (= action) order."""
    n_joints: int
    """Length of the action vector."""
    dt: float
    """Seconds per env step (timestep x frame_skip)."""
    pure_reward_key: str | None
    """Info key of the task-only term summed into the papers' "pure" return."""
    target_speed: float | None
    """Target speed v* of speed tasks (m/s), else None."""
    analysis_agent: str
    """Key of the synergy settings table ("HC", "FCheavy", "VA6dof", ...)."""
    gait: str | None
    """Gait coupling ("gallop", "trot", "trotv2") or None."""


# ------------------------------------------------------------------------------------ body requirements
def _root_x(m: mujoco.MjModel) -> bool:
    """qpos[0] is the forward position: the first joint is a slide along x, or a free joint."""
    if m.njnt == 0 or int(m.jnt_qposadr[0]) != 0:
        return False
    if int(m.jnt_type[0]) == int(mujoco.mjtJoint.mjJNT_FREE):
        return True
    return int(m.jnt_type[0]) == int(mujoco.mjtJoint.mjJNT_SLIDE) and np.allclose(m.jnt_axis[0], (1, 0, 0))


def _named(kind: mujoco.mjtObj, *names: str) -> Callable[[mujoco.MjModel], bool]:
    return lambda m: all(mujoco.mj_name2id(m, kind, n) >= 0 for n in names)


#: What a family may require of its body: name -> (check on the compiled model, what is missing, how to fix it).
REQUIREMENTS: dict[str, tuple[Callable[[mujoco.MjModel], bool], str, str]] = {
    "root_x": (_root_x, "a first joint that is a slide along x (planar root) or a free joint, at qpos[0]",
               "put the root slide 'rootx' (or a free joint) first in the model"),
    "free_root": (lambda m: m.nq >= 7 and int(m.jnt_type[0]) == int(mujoco.mjtJoint.mjJNT_FREE),
                  "a free joint as the first joint", "give the torso a <freejoint/> and list it first"),
    "torso": (lambda m: _named(mujoco.mjtObj.mjOBJ_BODY, "torso")(m)
              and _named(mujoco.mjtObj.mjOBJ_GEOM, "torso", "head")(m),
              "a body 'torso' with geoms 'torso' and 'head'", "rename the torso body/geom and the head geom"),
    "fingertip": (_named(mujoco.mjtObj.mjOBJ_BODY, "fingertip"), "a body named 'fingertip'",
                  "name the end body 'fingertip'"),
}  # fmt: skip


def _actuated_joints(m: mujoco.MjModel, where: str) -> np.ndarray:
    """The joint of each actuator, in actuator order; every actuator must drive one hinge or slide."""
    joint_ids = m.actuator_trnid[:, 0]
    if m.nu == 0 or np.any(m.actuator_trntype != int(mujoco.mjtTrn.mjTRN_JOINT)):
        raise MotorsynergyError(
            "every actuator must drive a joint (motor on a hinge or slide), and there must be at least one",
            where=where,
            fix="use <motor joint=...> actuators",
        )
    scalar = (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE))
    bad = [i for i in joint_ids if int(m.jnt_type[i]) not in scalar]
    if bad:
        raise MotorsynergyError(
            f"actuated joints must be hinges or slides; {[m.joint(i).name for i in bad]} are not", where=where
        )
    return joint_ids


# ------------------------------------------------------------------------------------------- the base
class BodyEnv(gym.Env):
    """Base class: a body, a frame-skipped step, seeding, rendering. Families subclass it (module docstring)."""

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["rgb_array"], "render_fps": 20}
    pure_reward_key: ClassVar[str | None] = None
    #: Body used when none is given.
    default_body: ClassVar[str] = "xml"
    #: MuJoCo steps per env step when ``frame_skip`` is not given.
    default_frame_skip: ClassVar[int] = 5
    #: Keys of :data:`REQUIREMENTS` the body must meet; checked once, at construction.
    requires: ClassVar[tuple[str, ...]] = ()
    #: Camera used by ``render`` when the body has one with this name.
    camera_names: ClassVar[tuple[str, ...]] = ("track", "side")

    def __init__(
        self,
        body: str | None = None,
        *,
        body_params: Mapping[str, Any] | None = None,
        frame_skip: int | None = None,
        energy_weight: float = 0.0,
        contact_forces: str = "reference",
        reset_noise_scale: float = 0.1,
        env_id: str | None = None,
        analysis_agent: str | None = None,
        render_mode: str | None = None,
        width: int = 480,
        height: int = 480,
        **task_params: Any,
    ) -> None:
        body = body or self.default_body
        body_params = dict(body_params or {})
        self.added_terms = terms.added_terms(type(self))  # reward terms registered beside the family's own
        for term in self.added_terms:
            setattr(self, str(term.weight), float(task_params.pop(str(term.weight), term.default_weight)))
        self.last_step: tuple[np.ndarray, np.ndarray] | None = None
        self._check_task_params(body, task_params)
        frame_skip = self.default_frame_skip if frame_skip is None else frame_skip
        if contact_forces not in CONTACT_FORCES:
            raise MotorsynergyError(
                f"contact_forces must be one of {CONTACT_FORCES}, got {contact_forces!r}", where="contact_forces"
            )
        if int(frame_skip) < 1:
            raise MotorsynergyError(f"frame_skip must be >= 1, got {frame_skip}", where="frame_skip")
        if render_mode not in (None, "rgb_array"):
            raise MotorsynergyError(
                f"render_mode must be None or 'rgb_array', got {render_mode!r}", where="render_mode"
            )
        where = str(body_params.get("path", body))
        spec = bodies.build(body, **body_params)
        self._edit_body(spec)
        self.model = bodies.compile_body(spec, where=where)
        self.data = mujoco.MjData(self.model)
        self.body_kind = body
        self.frame_skip = int(frame_skip)
        self.energy_weight = float(energy_weight)
        self.contact_forces = contact_forces
        self._physical_contacts = contact_forces == "physical"
        self.reset_noise_scale = float(reset_noise_scale)
        self.render_mode = render_mode
        self._width, self._height = int(width), int(height)
        self._renderer: mujoco.Renderer | None = None
        self.body_name = where

        m = self.model
        self._check_requirements(where)
        self._has_root = _root_x(self.model)  # a root x: record root_x_velocity each step
        joint_ids = _actuated_joints(m, where)
        self.joint_names = tuple(m.joint(i).name for i in joint_ids)
        self._qadr = m.jnt_qposadr[joint_ids].astype(np.intp)  # qpos address of each actuated joint
        self._gear = m.actuator_gear[:, 0].copy()
        self._abs_gear = np.abs(self._gear)
        self._nu = int(m.nu)
        self._act_shape = (self._nu,)
        self.dt = float(m.opt.timestep) * self.frame_skip
        self.total_mass = float(m.body_mass.sum())
        self.gravity = float(np.linalg.norm(m.opt.gravity))
        self.init_qpos = m.qpos0.copy()
        self.init_qvel = np.zeros(m.nv)
        self._env_id = env_id or "custom"
        self._analysis_agent = analysis_agent or "custom"
        self.metadata = dict(self.metadata, render_fps=round(1.0 / self.dt))
        self.action_space = gym.spaces.Box(-1.0, 1.0, shape=(self._nu,), dtype=np.float32)
        self._camera = next(
            (c for c in self.camera_names if mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_CAMERA, c) >= 0), -1
        )
        self._setup(**task_params)
        mujoco.mj_forward(m, self.data)  # size the observation space from one observation at qpos0
        obs = self._get_obs()
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, shape=obs.shape, dtype=np.float64)

    # -------------------------------------------------------------------------------------- parameters
    @classmethod
    def task_parameters(cls) -> dict[str, Any]:
        """Every keyword of this family with its default: the common ones, then the family's own weights."""
        out: dict[str, Any] = {}
        for fn in (BodyEnv.__init__, cls._setup):
            for p in inspect.signature(fn).parameters.values():
                if p.kind == p.KEYWORD_ONLY or (p.kind == p.POSITIONAL_OR_KEYWORD and p.name not in ("self",)):
                    out[p.name] = None if p.default is inspect.Parameter.empty else p.default
        out.pop("body_params", None)
        out.update({str(t.weight): t.default_weight for t in terms.added_terms(cls)})
        return out

    def _check_task_params(self, body: str, task_params: Mapping[str, Any]) -> None:
        own = set(inspect.signature(self._setup).parameters)
        unknown = sorted(set(task_params) - own)
        if unknown:
            internal = {"env_id", "render_mode", "width", "height"}  # set by make and the renderer, not by users
            options = sorted((set(self.task_parameters()) | set(bodies.body_parameters(body))) - internal)
            raise MotorsynergyError(
                f"unknown parameter(s) {unknown} for {type(self).__name__} with body {body!r}"
                f"{closest_names(unknown, options)}",
                where=f"{type(self).__name__}(...)",
                fix=f"use parameters among {options} (body parameters go in body_params=, or use tasks.make)",
            )

    def _check_requirements(self, where: str) -> None:
        for name in self.requires:
            check, what, fix = REQUIREMENTS[name]
            if not check(self.model):
                raise MotorsynergyError(
                    f"{type(self).__name__} needs {what}; this body has none", where=where, fix=f"{fix}, or use "
                    "another task family"
                )

    # ------------------------------------------------------------------------------- family hooks
    def _edit_body(self, spec: mujoco.MjSpec) -> None:
        """Add what the task shows in the scene (a visual target) to the built body, before it compiles."""

    def _setup(self) -> None:
        """Read the family's own keywords (each with a default) and set up its task state."""

    def _couple(self, action: np.ndarray) -> np.ndarray:
        """The action the body receives; by default the clipped policy action itself."""
        return action

    def _pre_step(self) -> None:
        """Readings of the state before the physics step (e.g. the arm's distance to its target)."""

    def _get_rew(self, action: np.ndarray, applied: np.ndarray, dtheta: np.ndarray) -> Reward:
        """The reward and its signed terms (plus the family's readings) for one step."""
        raise NotImplementedError

    def _post_step(self) -> None:
        """Task state that advances after the reward (targets that toggle or move)."""

    def _get_obs(self) -> np.ndarray:
        raise NotImplementedError

    def _terminated(self) -> bool:
        """Whether the step just taken ended the episode; the paper tasks never end (only truncation)."""
        return False

    @property
    def task_info(self) -> TaskInfo:
        return TaskInfo(
            env_id=self._env_id,
            body=self.body_name,
            joint_names=self.joint_names,
            n_joints=self._nu,
            dt=self.dt,
            pure_reward_key=self.pure_reward_key,
            target_speed=self._target_speed(),
            analysis_agent=self._analysis_agent,
            gait=self._gait(),
        )

    def _target_speed(self) -> float | None:
        return None

    def _gait(self) -> str | None:
        return None

    # ------------------------------------------------------------------------------------ named readouts
    def forward_position(self) -> float:
        """x of the root (qpos[0]: the planar root slide, or the free joint's x); needs ``root_x``."""
        return float(self.data.qpos[0])

    def root_height(self) -> float:
        """z of a free root (qpos[2]); needs ``free_root``."""
        return float(self.data.qpos[2])

    # ------------------------------------------------------------------------------------------- the step
    def step(self, action: Any):
        a = self._check_action(action)
        applied = self._couple(a)
        self._pre_step()
        dtheta = self._simulate(applied)
        if self.added_terms:
            self.last_step = (applied, dtheta)
        reward, info = self._get_rew(a, applied, dtheta)
        info[APPLIED_ACTION] = applied
        if self._has_root:  # the analysis contract: the distance window reads this, not an observation index
            info[ROOT_X_VELOCITY] = float(self.data.qvel[0])
        self._post_step()
        return self._get_obs(), reward, self._terminated(), False, info

    def _check_action(self, action: Any) -> np.ndarray:
        """The action as float64, clipped to [-1, 1]; wrong shape or non-finite values raise."""
        a = np.asarray(action, dtype=np.float64)
        if a.shape != self._act_shape:
            raise MotorsynergyError(
                f"action must have shape {self._act_shape} (one value per joint {list(self.joint_names)}), "
                f"got shape {a.shape}",
                where=f"{self._env_id}.step",
                fix="pass one number per actuated joint",
            )
        if not math.isfinite(a.sum()):
            raise MotorsynergyError(
                f"action contains NaN or infinite values: {a.tolist()}",
                where=f"{self._env_id}.step",
                fix="check the policy output; actions must be finite numbers in [-1, 1]",
            )
        return np.minimum(np.maximum(a, -1.0), 1.0)  # = np.clip, at half its call overhead

    def _simulate(self, applied: np.ndarray) -> np.ndarray:
        """Apply ``applied`` for ``frame_skip`` steps; return the change of the actuated joint angles."""
        data = self.data
        before = data.qpos[self._qadr]
        data.ctrl[:] = applied
        mujoco.mj_step(self.model, data, nstep=self.frame_skip)
        if self._physical_contacts:
            mujoco.mj_rnePostConstraint(self.model, data)
        return data.qpos[self._qadr] - before

    def _contact_forces(self) -> np.ndarray:
        """``clip(cfrc_ext, -1, 1)`` of every body, (nbody, 6); zero in "reference" mode
        (docs/reference.md, 'Ant tasks')."""
        if self._physical_contacts:
            return np.clip(self.data.cfrc_ext, -1.0, 1.0)
        return np.zeros((self.model.nbody, 6))

    # --------------------------------------------------------------------------------------------- reset
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        mujoco.mj_resetData(self.model, self.data)
        self._reset_state()
        mujoco.mj_forward(self.model, self.data)
        self._after_reset()
        return self._get_obs(), self._reset_info()

    def _reset_state(self) -> None:
        """Cheetah/ant reset noise (docs/reference.md, 'Cheetah bodies'): qpos0 + U(±s), qvel = s·N(0, 1)."""
        s = self.reset_noise_scale
        self.data.qpos[:] = self.init_qpos + self.np_random.uniform(-s, s, self.model.nq)
        self.data.qvel[:] = self.init_qvel + s * self.np_random.standard_normal(self.model.nv)

    def _after_reset(self) -> None:
        """Reset task state (targets, counters) after the physics state is set."""

    def _reset_info(self) -> dict[str, Any]:
        return {}

    # -------------------------------------------------------------------------------------------- render
    def render(self) -> np.ndarray | None:
        """An (height, width, 3) uint8 frame when ``render_mode="rgb_array"``, else None."""
        if self.render_mode != "rgb_array":
            return None
        if self._renderer is None:
            self._renderer = mujoco.Renderer(self.model, self._height, self._width)
        self._renderer.update_scene(self.data, camera=self._camera)
        return self._renderer.render()

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None


def add_marker(spec: mujoco.MjSpec, pos: tuple[float, float, float], size: tuple[float, float, float],
               name: str = "target") -> None:
    """A massless mocap body with one site, to show a target (it has no physics); none if ``name`` exists."""
    if any(b.name == name for b in spec.bodies):
        return
    body = spec.worldbody.add_body(name=name, pos=list(pos), mocap=True)
    body.add_site(name=name, size=list(size), rgba=[0.9, 0.2, 0.2, 0.6])
