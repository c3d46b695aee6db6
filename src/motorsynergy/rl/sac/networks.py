r"""The reference SAC policy: a tanh-squashed Gaussian with a softplus standard deviation.

The MLP outputs :math:`2|A|` values :math:`(\mu, x)`; :math:`\sigma = \mathrm{softplus}(x) + \sigma_{min}`,
:math:`u = \mu + \sigma\epsilon`, :math:`a = \tanh u`, and

.. math:: \log\pi(a|s) = \sum_i \log\mathcal{N}(u_i; \mu_i, \sigma_i) - \log(1 - \tanh^2 u_i + \varepsilon)

(reference ``gaussian_policy.py``, docs/reference.md, 'SAC'; stock SAC clips log σ to [−20, 2] and uses the
stable softplus form of the correction). The deterministic action is :math:`\tanh\mu`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import jax
import jax.numpy as jnp

from motorsynergy.rl.common.networks import MLP

__all__ = ["deterministic_action", "policy_network", "sample_action"]

#: log sqrt(2 pi), a Python float: computing it with jnp at import would start JAX's backend in
#: every process that imports the algorithms (a GPU coordinator would take device memory). It is
#: the same float32 as the jnp value the learning call used before.
_LOG_SQRT_2PI = 0.5 * math.log(2.0 * math.pi)


def policy_network(hidden: Sequence[int], act_dim: int, matmul_dtype: str = "float32") -> MLP:
    """The policy MLP: ``obs -> (mean, raw std)`` concatenated, shape ``(..., 2 * act_dim)``."""
    return MLP(tuple(hidden), 2 * act_dim, matmul_dtype)


def _mean_std(net: MLP, params: dict, obs: jax.Array, std_min: float) -> tuple[jax.Array, jax.Array]:
    out = net.apply(params, obs)
    mean, raw = jnp.split(out, 2, axis=-1)
    return mean, jax.nn.softplus(raw) + std_min


def sample_action(net: MLP, params: dict, obs: jax.Array, key: jax.Array, std_min: float,
                  log_prob_epsilon: float) -> tuple[jax.Array, jax.Array]:
    """Reparameterised sample ``a`` (shape ``(..., act_dim)``) and its log-probability (shape ``(...)``)."""
    mean, std = _mean_std(net, params, obs, std_min)
    noise = jax.random.normal(key, mean.shape, mean.dtype)
    u = mean + std * noise
    action = jnp.tanh(u)
    log_normal = -0.5 * noise**2 - jnp.log(std) - _LOG_SQRT_2PI
    log_prob = jnp.sum(log_normal - jnp.log(1.0 - action**2 + log_prob_epsilon), axis=-1)
    return action, log_prob


def deterministic_action(net: MLP, params: dict, obs: jax.Array) -> jax.Array:
    """``tanh(mean)``: the evaluation action."""
    mean, _ = jnp.split(net.apply(params, obs), 2, axis=-1)
    return jnp.tanh(mean)
