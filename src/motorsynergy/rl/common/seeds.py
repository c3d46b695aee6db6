"""Seed batching: the learner states of N seeds stepped together, behind one interface.

Two ways to hold N independent learner states (each seed equals its own single-seed run either way):

* :class:`VmappedSeeds` stacks them on a leading axis and maps the per-seed functions with ``jax.vmap``
  (one compiled call for all seeds; the default on accelerators);
* :class:`LoopedSeeds` keeps a list and calls the per-seed functions once per seed (the default on CPU,
  where a vmapped update is not faster).

The training loop only calls the methods of :class:`SeedBatch`; which class holds the states is decided once,
by :func:`seed_batch`.

What a learning call takes and returns is kept to few device buffers, because at small networks each
buffer costs more than its arithmetic (docs/benchmarks.md, sections 6 and 12): the batch arrives as **one**
packed array ``(batch, width)`` (the buffer's own rows, split inside the jit), the metrics leave as **one**
vector ``(n_metrics,)`` (columns in sorted name order), and evaluation passes only the policy's parameters,
not the whole learner state. At the shipped scales' learner shapes (64x64 with batch 128, 256x256 with
batch 256) this gives the numbers of five separate batch arrays bit for bit (``scripts/learner_fingerprint.py``
on every body of the plans); at 8x8 with batch 32 (the smoke scale), XLA fuses the split into its small
matrix products and the numbers move by one ulp (docs/benchmarks.md, section 12). The learner state itself
stays one buffer per leaf by default: packed into three flat buffers (``layout``, :mod:`.flatstate`,
``TrainConfig.learner_state = "flat"``) a 64x64 training loop runs 1.3-1.6x faster, but the numbers move
by one ulp.

The metrics of each step stay on the device until :meth:`SeedBatch.stack_metrics` stacks an epoch's of them
in one jitted call and reads them once (reading them step by step cost 94-152 µs per env step on a 2-core
CPU: docs/benchmarks.md, 'Per-call overhead').
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from motorsynergy.rl.common.flatstate import FlatLayout

__all__ = ["LoopedSeeds", "SeedBatch", "VmappedSeeds", "seed_batch"]

#: ``step_one(state, packed_batch, obs) -> (state, metrics, action)``: one update on a packed batch
#: ``(batch, width)``, then the next exploration action; ``metrics`` is one ``(n_metrics,)`` vector.
StepOne = Callable[[Any, jax.Array, jax.Array], tuple[Any, jax.Array, jax.Array]]
#: ``act_one(state, obs) -> (state, action)``: one exploration action.
ActOne = Callable[[Any, jax.Array], tuple[Any, jax.Array]]
#: ``eval_one(policy_params, obs) -> actions``: deterministic actions of a batch of observations.
EvalOne = Callable[[Any, jax.Array], jax.Array]
#: ``step_many_one(state, packed_batches, obs) -> (state, metrics, action)``: K scanned updates (packed
#: batches ``(K, batch, width)``, metrics ``(K, n_metrics)``), then the next exploration action.
StepManyOne = Callable[[Any, jax.Array, jax.Array], tuple[Any, jax.Array, jax.Array]]
#: ``policy_of(state) -> policy_params``: the part of a learner state that acts (a field, no computation).
PolicyOf = Callable[[Any], Any]


class SeedBatch:
    """N learner states and the jitted per-seed functions that step them (see the module docstring).

    Attributes ``step_fn``, ``act_fn`` and ``eval_fn`` are the jitted functions (vmapped or per seed);
    ``eval_fn`` takes ``policy_of(state)``, the policy's parameters alone.
    """

    def __init__(self, n_seeds: int, step_one: StepOne, act_one: ActOne, eval_one: EvalOne,
                 step_many_one: StepManyOne | None = None, policy_of: PolicyOf | None = None,
                 layout: FlatLayout | None = None) -> None:
        self.n_seeds = int(n_seeds)
        #: with a layout, each seed's state is held as its flat buffers (the functions must take those,
        #: :func:`.flatstate.flat_functions`); :meth:`set_states` and :meth:`states` still speak trees
        self.layout = layout
        self.policy_of: PolicyOf = policy_of if policy_of is not None else (lambda state: state)
        self.step_fn, self.act_fn, self.eval_fn = self._jit(step_one, act_one, eval_one)
        self.step_many_fn = self._jit_many(step_many_one) if step_many_one is not None else None
        self.state: Any = None
        #: ``[step] -> (..., n_metrics)`` stacked to ``(steps, ..., n_metrics)`` on the device, in one call
        self._stack = jax.jit(jnp.stack)
        #: ``[call] -> (K, ..., n_metrics)`` joined to ``(calls * K, ..., n_metrics)`` (K updates per call)
        self._concat = jax.jit(jnp.concatenate)

    def _jit_many(self, step_many_one: StepManyOne) -> Any:
        raise NotImplementedError

    def _jit(self, step_one: StepOne, act_one: ActOne, eval_one: EvalOne) -> tuple[Any, Any, Any]:
        raise NotImplementedError

    def set_states(self, states: Sequence[Any]) -> None:
        """Hold ``states`` (one learner-state tree per seed), as fresh device buffers.

        Fresh either way: the jitted steps donate the state, and an init that aliases two fields (say,
        target = online params) would otherwise donate one buffer twice.
        """
        self._hold([self.layout.pack_host(st) for st in states] if self.layout is not None else list(states))

    def states(self) -> list[Any]:
        """The learner state of each seed (host copies, trees whatever the layout)."""
        held = self._held()
        return [self.layout.unpack_host(h) for h in held] if self.layout is not None else held

    def _hold(self, states: list[Any]) -> None:
        raise NotImplementedError

    def _held(self) -> list[Any]:
        raise NotImplementedError

    def act(self, obs: np.ndarray) -> np.ndarray:
        """One exploration action per seed, (n_seeds, act_dim)."""
        raise NotImplementedError

    def learn(self, batch: Any, obs: np.ndarray) -> tuple[Any, np.ndarray]:
        """One update per seed on its packed batch (``(n_seeds, batch, width)``), then its next exploration
        action: (metrics, actions)."""
        raise NotImplementedError

    def learn_many(self, batches: Any, obs: np.ndarray) -> tuple[Any, np.ndarray]:
        """K updates per seed in one call (``batches``: ``(n_seeds, K, batch, width)``), then the next
        exploration actions: (metrics with a leading K axis, actions)."""
        raise NotImplementedError

    def stack_metrics(self, per_step: list[Any], names: Sequence[str],
                      blocks: bool = False) -> dict[str, np.ndarray]:
        """``{name: (n_steps, n_seeds)}`` from the metric vectors of :meth:`learn` (one entry per step) or,
        with ``blocks``, of :meth:`learn_many` (one K-long entry per call); ``names[i]`` is column ``i``."""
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

        def step_many(state: Any, batches: jax.Array, obs: jax.Array) -> tuple[Any, jax.Array, jax.Array]:
            state, metrics, action = many(state, batches, obs)  # metrics (n_seeds, K, n_metrics)
            return state, jnp.swapaxes(metrics, 0, 1), action  # (K, n_seeds, n_metrics), as stack_metrics joins

        return jax.jit(step_many, donate_argnums=0)

    def _hold(self, states: list[Any]) -> None:
        self.state = jax.tree.map(lambda *xs: jnp.stack(xs), *states)

    def _held(self) -> list[Any]:
        host = jax.device_get(self.state)
        return [jax.tree.map(lambda x, k=k: x[k], host) for k in range(self.n_seeds)]

    def act(self, obs: np.ndarray) -> np.ndarray:
        self.state, action = self.act_fn(self.state, obs)
        return np.asarray(action)

    def learn(self, batch: Any, obs: np.ndarray) -> tuple[Any, np.ndarray]:
        self.state, metrics, action = self.step_fn(self.state, batch, obs)
        return metrics, np.asarray(action)

    def learn_many(self, batches: Any, obs: np.ndarray) -> tuple[Any, np.ndarray]:
        self.state, metrics, action = self.step_many_fn(self.state, batches, obs)
        return metrics, np.asarray(action)

    def stack_metrics(self, per_step: list[Any], names: Sequence[str],
                      blocks: bool = False) -> dict[str, np.ndarray]:
        if not per_step:
            return {name: np.zeros((0, self.n_seeds), np.float32) for name in names}
        host = np.asarray((self._concat if blocks else self._stack)(per_step))  # (steps, n_seeds, n_metrics)
        return _named_columns(host, names)

    def eval_actions(self, obs: np.ndarray) -> np.ndarray:
        return np.asarray(self.eval_fn(self.policy_of(self.state), obs))


class LoopedSeeds(SeedBatch):
    """A list of states; every function called once per seed."""

    def _jit(self, step_one: StepOne, act_one: ActOne, eval_one: EvalOne) -> tuple[Any, Any, Any]:
        return jax.jit(step_one, donate_argnums=0), jax.jit(act_one, donate_argnums=0), jax.jit(eval_one)

    def _jit_many(self, step_many_one: StepManyOne) -> Any:
        return jax.jit(step_many_one, donate_argnums=0)

    def _hold(self, states: list[Any]) -> None:
        self.state = [jax.tree.map(lambda x: jnp.array(x, copy=True), st) for st in states]

    def _held(self) -> list[Any]:
        return list(jax.device_get(self.state))

    def act(self, obs: np.ndarray) -> np.ndarray:
        out = [self.act_fn(st, o) for st, o in zip(self.state, obs, strict=True)]
        self.state = [o[0] for o in out]
        return np.stack([np.asarray(o[1]) for o in out])

    def learn(self, batch: Any, obs: np.ndarray) -> tuple[Any, np.ndarray]:
        out = [self.step_fn(st, batch[k], obs[k]) for k, st in enumerate(self.state)]
        self.state = [o[0] for o in out]
        return [o[1] for o in out], np.stack([np.asarray(o[2]) for o in out])

    def learn_many(self, batches: Any, obs: np.ndarray) -> tuple[Any, np.ndarray]:
        out = [self.step_many_fn(st, batches[k], obs[k]) for k, st in enumerate(self.state)]
        self.state = [o[0] for o in out]
        return [o[1] for o in out], np.stack([np.asarray(o[2]) for o in out])

    def stack_metrics(self, per_step: list[Any], names: Sequence[str],
                      blocks: bool = False) -> dict[str, np.ndarray]:
        if not per_step:
            return {name: np.zeros((0, self.n_seeds), np.float32) for name in names}
        join = self._concat if blocks else self._stack
        host = np.stack([np.asarray(join([m[k] for m in per_step])) for k in range(self.n_seeds)], axis=1)
        return _named_columns(host, names)  # host: (steps, n_seeds, n_metrics)

    def eval_actions(self, obs: np.ndarray) -> np.ndarray:
        return np.stack([np.asarray(self.eval_fn(self.policy_of(st), o))
                         for st, o in zip(self.state, obs, strict=True)])


def _named_columns(host: np.ndarray, names: Sequence[str]) -> dict[str, np.ndarray]:
    """``{names[i]: host[..., i]}``; the names must be the update's metric names in sorted order, all of them
    (a vector's columns carry no names, so a shorter or reordered list would label them wrongly)."""
    if host.shape[-1] != len(names):
        raise ValueError(f"{host.shape[-1]} metric columns but {len(names)} names: pass every metric name, sorted")
    return {name: host[..., i] for i, name in enumerate(names)}


def seed_batch(mode: str) -> type[SeedBatch]:
    """The class for ``TrainConfig.seed_batching``: "vmap", "loop", or "auto" (vmap off the CPU)."""
    vmapped = mode == "vmap" or (mode == "auto" and jax.default_backend() != "cpu")
    return VmappedSeeds if vmapped else LoopedSeeds
