"""The replay buffer: a FIFO ring of transitions on the host, one ring per seed, each transition one packed row.

Impure edge of the learner: host state that the jitted update never rewrites. The buffer lives in numpy on
purpose: a jitted update that also rewrites a 1M-row device buffer copies the whole buffer every step
(measured 6x slower on a 2-core CPU), whereas a host gather of 256 rows costs microseconds. All seeds
insert in lock-step, so they share ``pointer`` and ``size``; each seed samples its own indices with its
own generator.

Each transition is one float32 row ``[obs | action | reward | next_obs | terminal]`` of
:attr:`ReplayBuffer.width` values, so a batch is **one** gather (:meth:`ReplayBuffer.sample`) instead of
five, and it reaches the learner as that one array: the jitted learning call splits it into the five
arrays of a :class:`Batch` itself (:func:`unpack_batch`), which saves four host-to-device transfers per
step; at the shipped scales' learner shapes it gives the numbers of five arrays bit for bit, at 8x8 networks
they move by one ulp (docs/benchmarks.md, section 12). The fields stay readable as views (``buffer.obs``,
...), and a checkpoint stores them by name, as before.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np

from motorsynergy.errors import MotorsynergyError

__all__ = ["Batch", "ReplayBuffer", "unpack_batch"]

_FIELDS = ("obs", "action", "reward", "next_obs", "terminal")


class Batch(NamedTuple):
    """A batch of transitions; arrays carry a leading seed axis ``(n_seeds, batch, ...)``."""

    obs: Any  # (n_seeds, batch, obs_dim)
    action: Any  # (n_seeds, batch, act_dim), in [-1, 1]
    reward: Any  # (n_seeds, batch)
    next_obs: Any  # (n_seeds, batch, obs_dim)
    terminal: Any  # (n_seeds, batch), 1.0 where the episode *terminated* (not truncated)


def _columns(obs_dim: int, act_dim: int) -> dict[str, tuple[int, int]]:
    """Field -> (first column, last column + 1) of a packed row."""
    widths = {"obs": obs_dim, "action": act_dim, "reward": 1, "next_obs": obs_dim, "terminal": 1}
    out, start = {}, 0
    for name in _FIELDS:
        out[name] = (start, start + widths[name])
        start += widths[name]
    return out


def unpack_batch(packed: Any, obs_dim: int, act_dim: int) -> Batch:
    """Split packed rows ``(..., batch, width)`` into a :class:`Batch` (numpy or inside a jit)."""
    cols = _columns(obs_dim, act_dim)
    fields = {name: packed[..., a:b] for name, (a, b) in cols.items()}
    return Batch(fields["obs"], fields["action"], fields["reward"][..., 0], fields["next_obs"],
                 fields["terminal"][..., 0])


class ReplayBuffer:
    """Preallocated float32 ring of ``capacity`` packed transitions per seed.

    Parameters
    ----------
    n_seeds, capacity, obs_dim, act_dim : int
        Shape of the store. ``np.zeros`` maps pages lazily, so memory grows as the ring fills.
    """

    def __init__(self, n_seeds: int, capacity: int, obs_dim: int, act_dim: int) -> None:
        self.n_seeds, self.capacity = int(n_seeds), int(capacity)
        self.obs_dim, self.act_dim = int(obs_dim), int(act_dim)
        self._cols = _columns(self.obs_dim, self.act_dim)
        self.width = self._cols["terminal"][1]
        self.data = np.zeros((n_seeds, capacity, self.width), np.float32)
        self.pointer = 0
        self.size = 0
        self._rows = np.arange(n_seeds)[:, None]

    def field(self, name: str) -> np.ndarray:
        """A view of one field over the whole ring: ``(n_seeds, capacity, ...)``."""
        a, b = self._cols[name]
        view = self.data[:, :, a:b]
        return view[..., 0] if name in ("reward", "terminal") else view

    obs = property(lambda self: self.field("obs"))
    action = property(lambda self: self.field("action"))
    reward = property(lambda self: self.field("reward"))
    next_obs = property(lambda self: self.field("next_obs"))
    terminal = property(lambda self: self.field("terminal"))

    def add(self, obs: np.ndarray, action: np.ndarray, reward: np.ndarray, next_obs: np.ndarray,
            terminal: np.ndarray) -> None:
        """Insert one transition per seed (each argument has a leading ``n_seeds`` axis)."""
        i = self.pointer
        row = self.data[:, i]
        c = self._cols
        row[:, c["obs"][0]:c["obs"][1]] = obs
        row[:, c["action"][0]:c["action"][1]] = action
        row[:, c["reward"][0]] = reward
        row[:, c["next_obs"][0]:c["next_obs"][1]] = next_obs
        row[:, c["terminal"][0]] = terminal
        self.pointer = (i + 1) % self.capacity
        self.size = min(self.size + 1, self.capacity)

    def sample_indices(self, rngs: list[np.random.Generator], batch_size: int) -> np.ndarray:
        """``(n_seeds, batch_size)`` row indices, uniform with replacement, seed ``k`` drawing from ``rngs[k]``."""
        return np.stack([rng.integers(0, self.size, batch_size) for rng in rngs])

    def sample(self, rngs: list[np.random.Generator], batch_size: int) -> np.ndarray:
        """``batch_size`` packed rows per seed, ``(n_seeds, batch_size, width)``, seed ``k`` drawing its row
        indices from ``rngs[k]`` (one gather; :func:`unpack_batch` gives the fields)."""
        idx = self.sample_indices(rngs, batch_size)
        out = np.empty((self.n_seeds, batch_size, self.width), np.float32)
        if self.n_seeds == 1:  # one gather straight into the output ('clip': no buffering; indices are valid)
            np.take(self.data[0], idx[0], axis=0, out=out[0], mode="clip")
        else:
            out[:] = self.data[self._rows, idx]
        return out

    def sample_stacked(self, rngs: list[np.random.Generator], batch_size: int, k: int) -> np.ndarray:
        """``k`` batches per seed stacked on axis 1, ``(n_seeds, k, batch, width)``: the input of K scanned
        updates (drawn in the order of ``k`` calls of :meth:`sample`)."""
        return np.stack([self.sample(rngs, batch_size) for _ in range(k)], axis=1)

    # -- checkpointing -------------------------------------------------------------------------
    def state_arrays(self) -> dict[str, np.ndarray]:
        """The filled part of the ring, field by field, plus pointer and size (for a checkpoint)."""
        arrays = {name: np.ascontiguousarray(self.field(name)[:, : self.size]) for name in _FIELDS}
        arrays["pointer"] = np.asarray(self.pointer, np.int64)
        arrays["size"] = np.asarray(self.size, np.int64)
        return arrays

    def load_state_arrays(self, arrays: dict[str, np.ndarray], where: str) -> None:
        """Restore from :meth:`state_arrays`; shapes are checked before anything is written."""
        size, pointer = int(arrays["size"]), int(arrays["pointer"])
        if not 0 <= size <= self.capacity or not 0 <= pointer < max(self.capacity, 1):
            raise MotorsynergyError(
                f"buffer size {size} / pointer {pointer} do not fit capacity {self.capacity}",
                where=where, fix="resume with the --buffer-size the run was started with",
            )
        for name in _FIELDS:
            want = (self.n_seeds, size, *self.field(name).shape[2:])
            if arrays[name].shape != want:
                raise MotorsynergyError(f"buffer array {name!r} has shape {arrays[name].shape}, expected {want}",
                                        where=where, fix="delete this checkpoint; it belongs to another run")
        for name in _FIELDS:
            self.field(name)[:, :size] = arrays[name]
        self.size, self.pointer = size, pointer
