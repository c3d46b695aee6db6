"""Reading a trained run's learner back from its checkpoint, for the training tests (no tests here)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from motorsynergy.rundata import checkpoint_dir, run_dir


def checkpoint_learner(results: str | Path, seed: int, epoch: int, algo: str = "sac",
                       env_id: str = "Pendulum-v1") -> dict[str, np.ndarray]:
    """The arrays of ``learner.npz`` of one seed's checkpoint ``epoch`` (experiment "default")."""
    path = checkpoint_dir(run_dir(results, "default", env_id, algo, seed), epoch) / "learner.npz"
    with np.load(path, allow_pickle=False) as f:
        return {k: f[k] for k in f.files}


def same_learner(a: dict[str, np.ndarray], b: dict[str, np.ndarray]) -> bool:
    """Whether two learners have the same arrays, bit for bit."""
    return a.keys() == b.keys() and all(np.array_equal(a[k], b[k]) for k in a)
