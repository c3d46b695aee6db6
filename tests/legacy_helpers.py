"""A small dataset in the reference layout (what the reference's collect_actions_SAC.py would have written),
shared by the legacy import tests (tests/synergy/test_legacy.py) and the reliability tests."""

from __future__ import annotations

import collections
from pathlib import Path

import numpy as np

N_EPISODES = 10

# ---------------------------------------------------------------------------------------------
# Writing a small dataset in the reference layout (what collect_actions_SAC.py would have written)
# ---------------------------------------------------------------------------------------------


def _episode(rng, length, n_joints, obs_dim, speed_index):
    t = np.arange(length)
    phase = rng.uniform(0, 2 * np.pi)
    base = np.sin(2 * np.pi * t / rng.uniform(15, 25) + phase)
    actions = np.tanh(base[:, None] * rng.uniform(0.5, 1.5, n_joints) + 0.3 * rng.normal(size=(length, n_joints)))
    states = rng.normal(size=(length, obs_dim))
    if speed_index is not None:
        states[:, speed_index] = 5.0 + rng.normal(size=length)  # sum of 500 reached after ~100 steps
    return actions, states


def _save_object(path: Path, value) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    np.save(path, value, allow_pickle=True)  # the test writes the reference's pickles itself


def _ragged_object(episodes):
    arr = np.empty(len(episodes), dtype=object)
    for i, ep in enumerate(episodes):
        arr[i] = [row for row in ep]  # per-episode lists of (D,) arrays, numpy 1.18 style
    return arr


def write_reference_checkpoint(root: Path, name: str, lengths, n_joints, obs_dim, speed_index, rng, pure=True):
    eps = [_episode(rng, n, n_joints, obs_dim, speed_index) for n in lengths]
    acts, states = [a for a, _ in eps], [s for _, s in eps]
    if len(set(lengths)) == 1:
        np.save(root / "actions_npy" / f"{name}.npy", np.stack(acts))
        np.save(root / "states_npy" / f"{name}.npy", np.stack(states))
    else:
        _save_object(root / "actions_npy" / f"{name}.npy", _ragged_object(acts))
        _save_object(root / "states_npy" / f"{name}.npy", _ragged_object(states))
    returns = rng.normal(3000, 500, size=len(lengths))
    energy = rng.uniform(100, 200, size=len(lengths))
    reward = collections.OrderedDict()
    for key, values in (("ori-return", returns), ("total-energy", energy)):
        reward[f"{key}-average"] = np.float64(values.mean())
        reward[f"{key}-min"] = np.float64(values.min())
        reward[f"{key}-max"] = np.float64(values.max())
        reward[f"{key}-std"] = np.float64(values.std())
    _save_object(root / "reward_energy_dict" / f"{name}.npy", reward)
    dicts = {"reward": reward}
    if pure:
        pure_returns = returns * 0.9
        dicts["pure"] = collections.OrderedDict(
            [("pure-return-average", float(pure_returns.mean())), ("pure-return-std", float(pure_returns.std()))]
        )
        _save_object(root / "pure_reward_dict" / f"{name}.npy", dicts["pure"])
    return acts, states, dicts


#: (base, trial, agent settings, {checkpoint: episode lengths}, pure dict written?)
HC = {"D": 6, "obs": 17, "speed": 8, "start": 200, "dist": 500.0, "fixed": None}
VA = {"D": 2, "obs": 8, "speed": None, "start": 300, "dist": None, "fixed": 400}
ragged = [1000, 990, 995, 1000, 999, 998, 1000, 1000, 997, 996]
DATASET = [
    (
        "HC_E0",
        "r1",
        HC,
        {100: [1000] * 10, 200: [5, *[900] * 9], 300: [600, *[650] * 9], 400: [250, *[280] * 9], 500: [1000] * 10},
        True,
    ),
    ("HC_E0_TD3", "v3r1", HC, {100: [1000] * 10, 200: ragged, 300: [1000] * 10}, False),
    ("VA_E0", "r2", VA, {1: [1000] * 10, 2: [500, *[520] * 9], 3: [1000] * 10}, True),
]


def write_reference_dataset(tmp_path: Path):
    root = tmp_path / "experiments_results" / "collected_actions" / "trajectory_npy"
    for sub in ("actions_npy", "states_npy", "reward_energy_dict", "pure_reward_dict"):
        (root / sub).mkdir(parents=True)
    rng = np.random.default_rng(42)
    data = {}
    for base, trial, agent, checkpoints, pure in DATASET:
        for c, lengths in checkpoints.items():
            name = f"{base}_C{c}_{trial}"
            data[name] = write_reference_checkpoint(
                root, name, lengths, agent["D"], agent["obs"], agent["speed"], rng, pure
            )
    return root, data
