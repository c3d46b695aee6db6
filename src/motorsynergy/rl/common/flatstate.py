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
        with_paths, self.treedef = jax.tree_util.tree_flatten_with_path(template)
        leaves = [x for _, x in with_paths]
        for path, x in with_paths:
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

    def _by_buffer(self, leaves: list[Any]) -> list[list[Any]]:
        """The leaves sorted into their buffers, in order (each buffer's list to be raveled and joined)."""
        if len(leaves) != len(self.slots):
            raise ValueError(f"a learner state of {len(leaves)} leaves, the layout has {len(self.slots)}")
        groups: list[list[Any]] = [[] for _ in self.dtypes]
        for (buffer, _, _, _), x in zip(self.slots, leaves, strict=True):
            groups[buffer].append(x)
        return groups

    def pack(self, state: Any) -> tuple[jax.Array, ...]:
        """The state's leaves raveled and concatenated, one buffer per dtype (traceable)."""
        return tuple(jnp.concatenate([jnp.ravel(x) for x in group])
                     for group in self._by_buffer(jax.tree.leaves(state)))

    def unpack(self, flats: tuple[jax.Array, ...]) -> Any:
        """The state back from its flat buffers (traceable; static slices)."""
        leaves = [jax.lax.slice(flats[b], (o,), (o + n,)).reshape(shape) for b, o, n, shape in self.slots]
        return jax.tree.unflatten(self.treedef, leaves)

    def pack_host(self, state: Any) -> tuple[np.ndarray, ...]:
        """:meth:`pack` with numpy, on host copies of the leaves (exact)."""
        groups = self._by_buffer([np.asarray(x) for x in jax.tree.leaves(jax.device_get(state))])
        return tuple(np.concatenate([x.astype(dtype, copy=False).ravel() for x in group])
                     for dtype, group in zip(self.dtypes, groups, strict=True))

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
    policy_apply, policy_of = functions["eval_one"], functions["policy_of"]

    def on_flats(fn: Callable) -> Callable:
        """``fn(state, *args) -> (state, *outputs)`` as ``(flats, *args) -> (flats, *outputs)``."""
        def flat_fn(flats: Any, *args: jax.Array) -> tuple[Any, ...]:
            state, *outputs = fn(layout.unpack(flats), *args)
            return (layout.pack(state), *outputs)

        return flat_fn

    def flat_eval_one(flats: Any, obs: jax.Array) -> jax.Array:
        return policy_apply(policy_of(layout.unpack(flats)), obs)

    return {**functions, **{name: on_flats(functions[name]) for name in ("step_one", "step_many_one", "act_one")},
            "eval_one": flat_eval_one, "policy_of": lambda flats: flats}
