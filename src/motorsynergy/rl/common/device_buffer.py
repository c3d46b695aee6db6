"""The replay buffer on the accelerator (``--buffer-device device``): the same ring of packed rows as
:class:`~motorsynergy.rl.common.buffer.ReplayBuffer`, its rows kept where the learner runs.

Why: on a GPU the host buffer copies every batch to the device (``batch x width`` floats per seed and step)
and blocks on it. Here a step sends one packed row per seed (the new transition) and ``batch`` row indices;
the insert is a jitted ``dynamic_update_slice`` on a *donated* ring, so it writes in place instead of copying
the ring, and the gather happens on the device. The indices are drawn on the host with the same per-seed
generators and in the same order as the host buffer's, and the gathered rows are the same float32 values,
so the learner sees the same batches and training gives the same numbers (``tests/rl/test_device_buffer.py``).

On a CPU the host buffer stays the default (``auto``): there the device *is* host memory, and a numpy gather
of 256 rows is cheaper than a dispatch.
"""

from __future__ import annotations

from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from motorsynergy.rl.common.buffer import ReplayBuffer

__all__ = ["DeviceReplayBuffer", "make_buffer", "wants_device_buffer"]


def wants_device_buffer(mode: str) -> bool:
    """``TrainConfig.buffer_device``: "device", "host", or "auto" (device off the CPU)."""
    return mode == "device" or (mode == "auto" and jax.default_backend() != "cpu")


def make_buffer(mode: str, n_seeds: int, capacity: int, obs_dim: int, act_dim: int) -> ReplayBuffer:
    """The replay buffer ``mode`` asks for (:func:`wants_device_buffer`)."""
    cls = DeviceReplayBuffer if wants_device_buffer(mode) else ReplayBuffer
    return cls(n_seeds, capacity, obs_dim, act_dim)


def _insert(data: jax.Array, rows: jax.Array, pointer: jax.Array) -> jax.Array:
    return jax.lax.dynamic_update_slice(data, rows[:, None, :], (jnp.int32(0), pointer, jnp.int32(0)))


class DeviceReplayBuffer(ReplayBuffer):
    """:class:`ReplayBuffer` with its ring as one device array (module docstring); same interface."""

    def __init__(self, n_seeds: int, capacity: int, obs_dim: int, act_dim: int) -> None:
        super().__init__(n_seeds, 0, obs_dim, act_dim)  # the host ring stays empty
        self.capacity = int(capacity)
        self.data = jnp.zeros((self.n_seeds, self.capacity, self.width), jnp.float32)
        self._insert = jax.jit(_insert, donate_argnums=0)
        rows = jnp.arange(self.n_seeds)

        def gather(data: jax.Array, idx: jax.Array) -> jax.Array:
            return data[rows.reshape((-1,) + (1,) * (idx.ndim - 1)), idx]  # (n_seeds, ..., batch, width)

        self._gather = jax.jit(gather)

    def field(self, name: str) -> np.ndarray:
        """A host copy of one field over the whole ring."""
        a, b = self._cols[name]
        view = np.asarray(self.data)[:, :, a:b]
        return view[..., 0] if name in ("reward", "terminal") else view

    def add(self, obs: np.ndarray, action: np.ndarray, reward: np.ndarray, next_obs: np.ndarray,
            terminal: np.ndarray) -> None:
        """Insert one transition per seed: one packed row per seed to the device, written in place."""
        rows = np.concatenate([np.asarray(obs, np.float32), np.asarray(action, np.float32),
                               np.asarray(reward, np.float32)[:, None], np.asarray(next_obs, np.float32),
                               np.asarray(terminal, np.float32)[:, None]], axis=1)
        self.data = self._insert(self.data, rows, np.int32(self.pointer))
        self.pointer = (self.pointer + 1) % self.capacity
        self.size = min(self.size + 1, self.capacity)

    def sample(self, rngs: list[np.random.Generator], batch_size: int) -> jax.Array:
        """``batch_size`` packed rows per seed, ``(n_seeds, batch, width)``, gathered on the device (indices
        drawn on the host)."""
        return self._gather(self.data, self.sample_indices(rngs, batch_size))

    def sample_stacked(self, rngs: list[np.random.Generator], batch_size: int, k: int) -> jax.Array:
        """``k`` batches per seed, ``(n_seeds, k, batch, width)``, in one gather."""
        idx = np.stack([self.sample_indices(rngs, batch_size) for _ in range(k)], axis=1)
        return self._gather(self.data, idx)

    def state_arrays(self) -> dict[str, np.ndarray]:
        host = np.asarray(self.data[:, : self.size])
        arrays: dict[str, Any] = {}
        for name, (a, b) in self._cols.items():
            column = host[:, :, a] if name in ("reward", "terminal") else host[:, :, a:b]
            arrays[name] = np.ascontiguousarray(column)
        arrays["pointer"] = np.asarray(self.pointer, np.int64)
        arrays["size"] = np.asarray(self.size, np.int64)
        return arrays

    def load_state_arrays(self, arrays: dict[str, np.ndarray], where: str) -> None:
        host = ReplayBuffer(self.n_seeds, self.capacity, self.obs_dim, self.act_dim)
        host.load_state_arrays(arrays, where)  # the same checks, then the rows to the device
        self.data = jax.device_put(host.data)
        self.size, self.pointer = host.size, host.pointer
