"""SAC and TD3 in JAX: jitted learners, host replay buffer, checkpoints, resume, vmapped seeds.

Public API (the contract in ``docs/architecture.md``)::

    train(config, progress_fn=None) -> [run dirs]     # one per seed
    load_policy(checkpoint_dir) -> Policy             # policy.act(obs (B, obs_dim)) -> (B, act_dim)
    list_checkpoints(run_dir) -> [(epoch, path)]      # complete checkpoints, epoch order

Configs: :class:`TrainConfig` (run) holding the algorithm's config (``SACConfig``, ``TD3Config``);
algorithms are looked up in :mod:`motorsynergy.rl.registry`.
"""

from __future__ import annotations

from motorsynergy.rl.common.checkpoint import list_checkpoints
from motorsynergy.rl.common.config import TrainConfig, default_config
from motorsynergy.rl.common.loop import Trainer, train
from motorsynergy.rl.policy import Policy, load_policy
from motorsynergy.rl.registry import algorithm_names, get_algorithm, register
from motorsynergy.rl.sac.config import SACConfig
from motorsynergy.rl.td3.config import TD3Config

__all__ = [
    "Policy",
    "SACConfig",
    "TD3Config",
    "TrainConfig",
    "Trainer",
    "algorithm_names",
    "default_config",
    "get_algorithm",
    "list_checkpoints",
    "load_policy",
    "register",
    "train",
]
