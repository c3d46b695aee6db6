"""Network building blocks shared by the learners (flax.linen).

Initialisation follows the reference's Keras defaults (B.5): Glorot-uniform kernels,
zero biases, ReLU hidden layers, a linear output layer.
"""

from __future__ import annotations

from collections.abc import Sequence

import flax.linen as nn
import jax
import jax.numpy as jnp

__all__ = ["MLP", "TwinQ"]


class MLP(nn.Module):
    """``Dense(ReLU)`` per hidden size, then a linear ``Dense(out_dim)``."""

    hidden: Sequence[int]
    out_dim: int

    @nn.compact
    def __call__(self, x: jax.Array) -> jax.Array:
        init = nn.initializers.glorot_uniform()
        for width in self.hidden:
            x = nn.relu(nn.Dense(width, kernel_init=init)(x))
        return nn.Dense(self.out_dim, kernel_init=init)(x)


class TwinQ(nn.Module):
    """Two independent Q-networks on ``concat(obs, act)`` (``double_feedforward_Q_function``).

    Returns ``(q1, q2)``, each of shape ``(batch,)``.
    """

    hidden: Sequence[int]

    @nn.compact
    def __call__(self, obs: jax.Array, act: jax.Array) -> tuple[jax.Array, jax.Array]:
        x = jnp.concatenate([obs, act], axis=-1)
        q1 = MLP(self.hidden, 1, name="q1")(x)[..., 0]
        q2 = MLP(self.hidden, 1, name="q2")(x)[..., 0]
        return q1, q2
