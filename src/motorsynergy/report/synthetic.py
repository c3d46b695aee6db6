"""Synthetic experiments shaped like real ones, for tests, benchmarks and trying the report without training.

Each run folder holds what ``motorsynergy run`` writes: ``run.json``, ``progress.csv``,
``rollouts/<epoch:06d>.npz`` (10 episodes of 1000 steps of the 4-joint arm by default) and then
the real ``synergy.csv``/``synergy_long.csv`` (:func:`motorsynergy.synergy.analyze_run`) and summaries
(:func:`motorsynergy.synergy.summarize_experiment`). The actions are sine waves whose joints become
more coordinated (a shared phase, less noise) as training goes on, so synergy areas rise with P,
and energy falls, roughly as in the papers.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from motorsynergy.fileio import atomic_write_json
from motorsynergy.rundata import Rollouts, episode_stats, rollout_path, run_dir, save_rollouts
from motorsynergy.synergy.analysis import analyze_run
from motorsynergy.synergy.settings import analysis_settings
from motorsynergy.synergy.summary import summarize_experiment
from motorsynergy.synergy.tables import write_csv

__all__ = ["make_synthetic_experiment", "make_synthetic_run"]

_PROGRESS = ("epoch", "env_steps", "train/return", "eval/return_mean", "eval/ori_return_mean", "eval/energy_mean")


def make_synthetic_run(
    run: str | os.PathLike[str],
    *,
    seed: int,
    epochs: Sequence[int],
    env_id: str = "VA4dof-Energy0-v0",
    algo: str = "sac",
    agent: str = "VA4dof",
    n_joints: int = 4,
    n_episodes: int = 10,
    n_steps: int = 1000,
    epoch_length: int = 1000,
    skill: float = 1.0,
    nan_epochs: Sequence[int] = (),
) -> Path:
    """Write one synthetic run folder (no ``synergy.csv`` yet); return its path.

    ``skill`` scales how fast coordination and P grow; checkpoints in ``nan_epochs`` get constant
    actions (all synergy areas NaN).
    """
    run = Path(run)
    rng = np.random.default_rng(seed)
    last = max(epochs)
    t = np.arange(n_steps)
    for epoch in epochs:
        progress = min(1.0, skill * epoch / last)
        phases = rng.normal(0, (1.0 - progress) * 2.0 + 0.05, size=n_joints)
        amplitude = np.linspace(0.9, 0.4, n_joints)
        actions = np.empty((n_episodes, n_steps, n_joints))
        for e in range(n_episodes):
            base = np.sin(2 * np.pi * t / 50.0 + rng.uniform(0, 0.3))[:, None]
            shifted = np.sin(2 * np.pi * t[:, None] / 50.0 + phases[None, :])
            signal = progress * base + (1 - progress) * shifted
            noise = rng.normal(0, 0.5 * (1 - progress) + 0.05, size=(n_steps, n_joints))
            actions[e] = np.clip(amplitude * signal + noise, -1, 1)
        if epoch in nan_epochs:
            actions[:] = 0.25
        energy = np.abs(actions).sum(axis=2) * (0.02 + 0.03 * (1 - progress))
        reward = -1.0 + 0.9 * progress + rng.normal(0, 0.05, size=(n_episodes, n_steps))
        info = {"ori_reward": reward, "energy": energy, "reward_dist": reward}
        lengths = np.full(n_episodes, n_steps)
        save_rollouts(
            rollout_path(run, epoch),
            Rollouts(
                actions=actions,
                observations=np.zeros((n_episodes, n_steps, 2)),
                lengths=lengths,
                epoch=int(epoch),
                reset_seeds=np.arange(n_episodes) + 1_000_000,
                info=info,
                stats=episode_stats(info, lengths, pure_key="reward_dist"),
            ),
        )
    _write_progress_and_record(run, rng, env_id=env_id, algo=algo, seed=seed, agent=agent, last=last,
                               epoch_length=epoch_length, skill=skill)
    return run


def _write_progress_and_record(run: Path, rng: np.random.Generator, *, env_id: str, algo: str, seed: int,
                               agent: str, last: int, epoch_length: int, skill: float) -> None:
    """``progress.csv`` (one row per epoch) and ``run.json`` of a synthetic run."""
    rows = []
    for epoch in range(1, last + 1):
        progress = min(1.0, skill * epoch / last)
        rows.append(
            {
                "epoch": epoch,
                "env_steps": epoch * epoch_length,
                "train/return": -1000 + 900 * progress + float(rng.normal(0, 20)),
                "eval/return_mean": -1000 + 920 * progress + float(rng.normal(0, 10)),
                "eval/ori_return_mean": -1000 + 900 * progress + float(rng.normal(0, 10)),
                "eval/energy_mean": 60 - 30 * progress + float(rng.normal(0, 1)),
            }
        )
    write_csv(run / "progress.csv", _PROGRESS, rows)
    atomic_write_json(
        run / "run.json",
        {
            "env_id": env_id,
            "env_kwargs": {},
            "algo": algo,
            "seed": seed,
            "analysis_agent": agent,
            "target_speed": None,
            "status": "complete",
            "name": "",
            "config": {"epoch_length": epoch_length, "epochs": last, "seed": seed},
            "versions": {"motorsynergy": "synthetic", "numpy": np.__version__},
            "epoch": last,
            "env_steps": last * epoch_length,
            "started_at": "2026-01-01T00:00:00Z",
            "updated_at": "2026-01-01T01:00:00Z",
            "wall_time_s": 3600.0,
            "synthetic": True,
        },
    )


def make_synthetic_experiment(
    experiment: str | os.PathLike[str],
    *,
    seeds: Sequence[int] = (1, 2),
    checkpoints: int = 5,
    every: int = 2,
    envs: Sequence[tuple[str, str, float, str]] = (("VA4dof-Energy0-v0", "sac", 1.0, "VA4dof"),),
    analyze: bool = True,
    **options: object,
) -> Path:
    """An experiment folder of synthetic runs, analysed and summarised; returns its path.

    ``envs`` holds ``(env_id, algo, skill, analysis agent)``, one run per seed each (the joint count
    comes from the agent's analysis settings); checkpoints are epochs ``every, 2*every, ...,
    checkpoints*every``.
    """
    root = Path(experiment)
    epochs = [every * (i + 1) for i in range(checkpoints)]
    for env_id, algo, skill, agent in envs:
        n_joints = analysis_settings(agent).n_joints
        for seed in seeds:
            run = run_dir(root.parent, root.name, env_id, algo, seed)
            make_synthetic_run(
                run,
                seed=seed,
                epochs=epochs,
                env_id=env_id,
                algo=algo,
                skill=skill,  # type: ignore[arg-type]
                agent=agent,
                n_joints=n_joints,
                **options,
            )
            if analyze:
                analyze_run(run)
    if analyze:
        summarize_experiment(root)
    return root
