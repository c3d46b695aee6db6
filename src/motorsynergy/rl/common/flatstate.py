"""A learner state held as one flat buffer per dtype, for ``TrainConfig.learner_state = "flat"``.

Why: the learning call takes and returns the whole learner state, donated. For SAC that is 74 arrays, and at
small networks each buffer passed in and out costs more than its arithmetic: at 64x64 about 200 µs of a
0.5-1.4 ms call (docs/benchmarks.md, sections 10 and 16). Held as three flat buffers (float32, int32, uint32),
the state is sliced into its leaves inside the jit and concatenated back at its end, and a 64x64 training
loop ran 1.3-1.6x as many env steps per second on one core (nothing changes at 256x256, where the arithmetic
dominates).

The price is in the last bits: XLA fuses the packed program differently (it inlines the Adam step of the
critics' last layer into their Polyak average, which the leaf-per-buffer program keeps apart), so the first
update's target critic differs by one ulp and a chaotic training run turns that into another learning curve.
``jax.lax.optimization_barrier`` does not prevent it (XLA's CPU pipeline removes the barrier before fusion;
``benchmarks/bench_packed_state.py``). So ``"leaves"`` stays the default, and a run records which layout
trained it (``learner_state`` in run.json). Packing and unpacking themselves are exact: a state round-trips
bit for bit, and checkpoints always store the leaves (a run may resume with either layout).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from motorsynergy.errors import MotorsynergyError

__all__ = ["FlatLayout", "flat_functions"]


class FlatLayout:
    """Where each leaf of a learner state lies in one flat buffer per dtype (leaves in tree order).

    ``pack`` and ``unpack`` work inside a jit (and under ``jax.vmap``); ``pack_host`` and ``unpack_host`` on
    host arrays, with numpy (what checkpoints and :meth:`SeedBatch.states` see).
    """

    def __init__(self, template: Any) -> None:
        leaves, self.treedef = jax.tree.flatten(template)
        for path, x in jax.tree_util.tree_flatten_with_path(template)[0]:
            if not isinstance(getattr(x, "dtype", None), np.dtype):  # e.g. a typed PRNG key (jax.random.key)
                raise MotorsynergyError(
                    f"learner_state = 'flat' needs every leaf of the learner state to be a plain numeric array; "
                    f"{jax.tree_util.keystr(path) or 'the state'} has dtype {getattr(x, 'dtype', type(x))}",
                    where="training config, learner_state",
                    fix="use --learner-state leaves for this algorithm, or hold its keys as "
                        "jax.random.PRNGKey arrays")
        self.dtypes: list[np.dtype] = sorted({np.dtype(x.dtype) for x in leaves}, key=lambda d: d.str)
        offsets = [0] * len(self.dtypes)
        #: per leaf: (buffer index, offset, size, shape)
        self.slots: list[tuple[int, int, int, tuple[int, ...]]] = []
        for x in leaves:
            buffer, size = self.dtypes.index(np.dtype(x.dtype)), int(np.prod(x.shape))
            self.slots.append((buffer, offsets[buffer], size, tuple(x.shape)))
            offsets[buffer] += size
        self.sizes = tuple(offsets)

    def _check(self, leaves: list[Any]) -> None:
        if len(leaves) != len(self.slots):
            raise ValueError(f"a learner state of {len(leaves)} leaves, the layout has {len(self.slots)}")

    def pack(self, state: Any) -> tuple[jax.Array, ...]:
        """The state's leaves raveled and concatenated, one buffer per dtype (traceable)."""
        leaves = jax.tree.leaves(state)
        self._check(leaves)
        groups: list[list[jax.Array]] = [[] for _ in self.dtypes]
        for (buffer, _, _, _), x in zip(self.slots, leaves, strict=True):
            groups[buffer].append(jnp.ravel(x))
        return tuple(jnp.concatenate(group) for group in groups)

    def unpack(self, flats: tuple[jax.Array, ...]) -> Any:
        """The state back from its flat buffers (traceable; static slices)."""
        leaves = [jax.lax.slice(flats[b], (o,), (o + n,)).reshape(shape) for b, o, n, shape in self.slots]
        return jax.tree.unflatten(self.treedef, leaves)

    def pack_host(self, state: Any) -> tuple[np.ndarray, ...]:
        """:meth:`pack` with numpy, on host copies of the leaves (exact)."""
        leaves = [np.asarray(x) for x in jax.tree.leaves(jax.device_get(state))]
        self._check(leaves)
        groups: list[list[np.ndarray]] = [[] for _ in self.dtypes]
        for (buffer, _, _, _), x in zip(self.slots, leaves, strict=True):
            groups[buffer].append(x.astype(self.dtypes[buffer], copy=False).ravel())
        return tuple(np.concatenate(group) for group in groups)

    def unpack_host(self, flats: tuple[np.ndarray, ...]) -> Any:
        """:meth:`unpack` with numpy: one copied array per leaf (exact)."""
        flats = tuple(np.asarray(f) for f in flats)
        if tuple(f.shape for f in flats) != tuple((n,) for n in self.sizes):
            raise ValueError(f"flat buffers of shapes {[f.shape for f in flats]}, the layout has {self.sizes}")
        leaves = [flats[b][o:o + n].reshape(shape).copy() for b, o, n, shape in self.slots]
        return jax.tree.unflatten(self.treedef, leaves)


def flat_functions(layout: FlatLayout, functions: dict[str, Callable]) -> dict[str, Callable]:
    """:func:`motorsynergy.rl.common.loop.learner_functions`' per-seed functions on flat states.

    ``step_one``, ``step_many_one`` and ``act_one`` take and return the flat buffers; ``eval_one`` takes them
    and acts with the policy's parameters inside; ``policy_of`` is then the identity (the whole flat state
    goes to ``eval_one``: three buffers, fewer than the policy's own six).
    """
    step_one, step_many_one, act_one = functions["step_one"], functions["step_many_one"], functions["act_one"]
    policy_apply, policy_of = functions["eval_one"], functions["policy_of"]

    def flat_step_one(flats: Any, packed: jax.Array, obs: jax.Array) -> tuple[Any, jax.Array, jax.Array]:
        state, metrics, action = step_one(layout.unpack(flats), packed, obs)
        return layout.pack(state), metrics, action

    def flat_step_many_one(flats: Any, packed: jax.Array, obs: jax.Array) -> tuple[Any, jax.Array, jax.Array]:
        state, metrics, action = step_many_one(layout.unpack(flats), packed, obs)
        return layout.pack(state), metrics, action

    def flat_act_one(flats: Any, obs: jax.Array) -> tuple[Any, jax.Array]:
        state, action = act_one(layout.unpack(flats), obs)
        return layout.pack(state), action

    def flat_eval_one(flats: Any, obs: jax.Array) -> jax.Array:
        return policy_apply(policy_of(layout.unpack(flats)), obs)

    return {**functions, "step_one": flat_step_one, "step_many_one": flat_step_many_one, "act_one": flat_act_one,
            "eval_one": flat_eval_one, "policy_of": lambda flats: flats}
