"""Seed batching: the learner states of N seeds stepped together, behind one interface.

Two ways to hold N independent learner states (each seed equals its own single-seed run either way):

* :class:`VmappedSeeds` stacks them on a leading axis and maps the per-seed functions with ``jax.vmap``
  (one compiled call for all seeds; the default on accelerators);
* :class:`LoopedSeeds` keeps a list and calls the per-seed functions once per seed (the default on CPU,
  where a vmapped update is not faster).

The training loop only calls the methods of :class:`SeedBatch`; which class holds the states is decided once,
by :func:`seed_batch`.

The metrics of each step stay on the device until :meth:`SeedBatch.stack_metrics` stacks an epoch's of them
in one jitted call and reads them once (reading them step by step cost 94-152 µs per env step on a 2-core
CPU: docs/benchmarks.md, 'Per-call overhead'). The learning call itself keeps its exact signature
(state, five batch arrays, observation): any other layout of its inputs, a packed batch or a packed
state, lets XLA fuse the update differently, and its numbers move by one ulp, which a chaotic training
run then turns into another learning curve.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from motorsynergy.rl.common.buffer import Batch

__all__ = ["LoopedSeeds", "SeedBatch", "VmappedSeeds", "seed_batch"]

#: ``step_one(state, batch, obs) -> (state, metrics, action)``: one update, then the next exploration action.
StepOne = Callable[[Any, Batch, jax.Array], tuple[Any, dict, jax.Array]]
#: ``act_one(state, obs) -> (state, action)``: one exploration action.
ActOne = Callable[[Any, jax.Array], tuple[Any, jax.Array]]
#: ``eval_one(state, obs) -> actions``: deterministic actions of a batch of observations.
EvalOne = Callable[[Any, jax.Array], jax.Array]
#: ``step_many_one(state, batches, obs) -> (state, metrics, action)``: K scanned updates (batches with a
#: leading K axis, metrics K long), then the next exploration action.
StepManyOne = Callable[[Any, Batch, jax.Array], tuple[Any, dict, jax.Array]]


class SeedBatch:
    """N learner states and the jitted per-seed functions that step them (see the module docstring).

    Attributes ``step_fn``, ``act_fn`` and ``eval_fn`` are the jitted functions (vmapped or per seed).
    """

    def __init__(self, n_seeds: int, step_one: StepOne, act_one: ActOne, eval_one: EvalOne,
                 step_many_one: StepManyOne | None = None) -> None:
        self.n_seeds = int(n_seeds)
        self.step_fn, self.act_fn, self.eval_fn = self._jit(step_one, act_one, eval_one)
        self.step_many_fn = self._jit_many(step_many_one) if step_many_one is not None else None
        self.state: Any = None
        #: ``[step][name] -> array`` stacked to ``{name: (steps, ...)}`` on the device, in one call
        self._stack = jax.jit(lambda steps: {name: jnp.stack([m[name] for m in steps]) for name in steps[0]})
        #: ``[call][name] -> (K, ...)`` joined to ``{name: (calls * K, ...)}`` (K updates per call)
        self._concat = jax.jit(lambda calls: {name: jnp.concatenate([m[name] for m in calls])
                                              for name in calls[0]})

    def _jit_many(self, step_many_one: StepManyOne) -> Any:
        raise NotImplementedError

    def _jit(self, step_one: StepOne, act_one: ActOne, eval_one: EvalOne) -> tuple[Any, Any, Any]:
        raise NotImplementedError

    def set_states(self, states: Sequence[Any]) -> None:
        """Hold ``states`` (one per seed), as fresh device buffers.

        Fresh either way: the jitted steps donate the state, and an init that aliases two fields (say,
        target = online params) would otherwise donate one buffer twice.
        """
        raise NotImplementedError

    def states(self) -> list[Any]:
        """The learner state of each seed (host copies)."""
        raise NotImplementedError

    def act(self, obs: np.ndarray) -> np.ndarray:
        """One exploration action per seed, (n_seeds, act_dim)."""
        raise NotImplementedError

    def learn(self, batch: Batch, obs: np.ndarray) -> tuple[Any, np.ndarray]:
        """One update per seed on its batch, then its next exploration action: (metrics, actions)."""
        raise NotImplementedError

    def learn_many(self, batches: Batch, obs: np.ndarray) -> tuple[Any, np.ndarray]:
        """K updates per seed in one call (``batches``: ``(n_seeds, K, batch, ...)``), then the next
        exploration actions: (metrics with a leading K axis, actions)."""
        raise NotImplementedError

    def stack_metrics(self, per_step: list[Any], names: Sequence[str],
                      blocks: bool = False) -> dict[str, np.ndarray]:
        """``{name: (n_steps, n_seeds)}`` from the metrics of :meth:`learn` (one entry per step) or, with
        ``blocks``, of :meth:`learn_many` (one K-long entry per call)."""
        raise NotImplementedError

    def eval_actions(self, obs: np.ndarray) -> np.ndarray:
        """Deterministic actions, (n_seeds, n_obs, act_dim) for observations (n_seeds, n_obs, obs_dim)."""
        raise NotImplementedError


class VmappedSeeds(SeedBatch):
    """The states stacked on a leading axis; every function ``jax.vmap``-ed over it."""

    def _jit(self, step_one: StepOne, act_one: ActOne, eval_one: EvalOne) -> tuple[Any, Any, Any]:
        return (jax.jit(jax.vmap(step_one), donate_argnums=0), jax.jit(jax.vmap(act_one), donate_argnums=0),
                jax.jit(jax.vmap(eval_one)))  # fmt: skip

    def _jit_many(self, step_many_one: StepManyOne) -> Any:
        many = jax.vmap(step_many_one)

        def step_many(state: Any, batches: Batch, obs: jax.Array) -> tuple[Any, dict, jax.Array]:
            state, metrics, action = many(state, batches, obs)
            return state, jax.tree.map(lambda m: m.T, metrics), action  # (K, n_seeds), as stack_metrics joins

        return jax.jit(step_many, donate_argnums=0)

    def set_states(self, states: Sequence[Any]) -> None:
        self.state = jax.tree.map(lambda *xs: jnp.stack(xs), *states)

    def states(self) -> list[Any]:
        host = jax.device_get(self.state)
        return [jax.tree.map(lambda x, k=k: x[k], host) for k in range(self.n_seeds)]

    def act(self, obs: np.ndarray) -> np.ndarray:
        self.state, action = self.act_fn(self.state, obs)
        return np.asarray(action)

    def learn(self, batch: Batch, obs: np.ndarray) -> tuple[Any, np.ndarray]:
        self.state, metrics, action = self.step_fn(self.state, batch, obs)
        return metrics, np.asarray(action)

    def learn_many(self, batches: Batch, obs: np.ndarray) -> tuple[Any, np.ndarray]:
        self.state, metrics, action = self.step_many_fn(self.state, batches, obs)
        return metrics, np.asarray(action)

    def stack_metrics(self, per_step: list[Any], names: Sequence[str],
                      blocks: bool = False) -> dict[str, np.ndarray]:
        if not per_step:
            return {name: np.zeros((0, self.n_seeds), np.float32) for name in names}
        host = jax.device_get((self._concat if blocks else self._stack)(per_step))  # (steps, n_seeds) each
        return {name: np.asarray(host[name]) for name in names}

    def eval_actions(self, obs: np.ndarray) -> np.ndarray:
        return np.asarray(self.eval_fn(self.state, obs))


class LoopedSeeds(SeedBatch):
    """A list of states; every function called once per seed."""

    def _jit(self, step_one: StepOne, act_one: ActOne, eval_one: EvalOne) -> tuple[Any, Any, Any]:
        return jax.jit(step_one, donate_argnums=0), jax.jit(act_one, donate_argnums=0), jax.jit(eval_one)

    def _jit_many(self, step_many_one: StepManyOne) -> Any:
        return jax.jit(step_many_one, donate_argnums=0)

    def set_states(self, states: Sequence[Any]) -> None:
        self.state = [jax.tree.map(lambda x: jnp.array(x, copy=True), st) for st in states]

    def states(self) -> list[Any]:
        return list(jax.device_get(self.state))

    def act(self, obs: np.ndarray) -> np.ndarray:
        out = [self.act_fn(st, o) for st, o in zip(self.state, obs, strict=True)]
        self.state = [o[0] for o in out]
        return np.stack([np.asarray(o[1]) for o in out])

    def learn(self, batch: Batch, obs: np.ndarray) -> tuple[Any, np.ndarray]:
        out = [self.step_fn(st, Batch(*(x[k] for x in batch)), obs[k]) for k, st in enumerate(self.state)]
        self.state = [o[0] for o in out]
        return [o[1] for o in out], np.stack([np.asarray(o[2]) for o in out])

    def learn_many(self, batches: Batch, obs: np.ndarray) -> tuple[Any, np.ndarray]:
        out = [self.step_many_fn(st, Batch(*(x[k] for x in batches)), obs[k]) for k, st in enumerate(self.state)]
        self.state = [o[0] for o in out]
        return [o[1] for o in out], np.stack([np.asarray(o[2]) for o in out])

    def stack_metrics(self, per_step: list[Any], names: Sequence[str],
                      blocks: bool = False) -> dict[str, np.ndarray]:
        if not per_step:
            return {name: np.zeros((0, self.n_seeds), np.float32) for name in names}
        join = self._concat if blocks else self._stack
        per_seed = [jax.device_get(join([m[k] for m in per_step])) for k in range(self.n_seeds)]
        return {name: np.stack([np.asarray(p[name]) for p in per_seed], axis=1) for name in names}

    def eval_actions(self, obs: np.ndarray) -> np.ndarray:
        return np.stack([np.asarray(self.eval_fn(st, o)) for st, o in zip(self.state, obs, strict=True)])


def seed_batch(mode: str) -> type[SeedBatch]:
    """The class for ``TrainConfig.seed_batching``: "vmap", "loop", or "auto" (vmap off the CPU)."""
    vmapped = mode == "vmap" or (mode == "auto" and jax.default_backend() != "cpu")
    return VmappedSeeds if vmapped else LoopedSeeds
