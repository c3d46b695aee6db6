"""SAC and TD3 in JAX: jitted learners, host replay buffer, checkpoints, resume, vmapped seeds.

Public API (the contract in ``docs/architecture.md``)::

    train(config, progress_fn=None) -> [run dirs]     # one per seed
    load_policy(checkpoint_dir) -> Policy             # policy.act(obs (B, obs_dim)) -> (B, act_dim)
    list_checkpoints(run_dir) -> [(epoch, path)]      # complete checkpoints, epoch order

Configs: :class:`TrainConfig` (run) holding the algorithm's config (``SACConfig``, ``TD3Config``);
algorithms are looked up in :mod:`motorsynergy.rl.registry`.
"""

from __future__ import annotations

from motorsynergy._lazy import lazy_attributes

#: name -> module: the API loads lazily (importing JAX takes seconds), so that the configs
#: (``motorsynergy.rl.sac.config`` ...) can be read by the command-line help without it.
_WHERE = {
    "list_checkpoints": "common.checkpoint",
    "TrainConfig": "common.config",
    "default_config": "common.config",
    "Trainer": "common.loop",
    "train": "common.loop",
    "Policy": "policy",
    "load_policy": "policy",
    "algorithm_names": "registry",
    "get_algorithm": "registry",
    "register": "registry",
    "SACConfig": "sac.config",
    "TD3Config": "td3.config",
}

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


__getattr__ = lazy_attributes(__name__, _WHERE)
