"""Env-steps per second of motorsynergy envs against Gymnasium's HalfCheetah-v5, in one run.

Usage::

    PYTHONPATH=src python benchmarks/bench_envs.py [--steps 20000] [--repeats 3] [--out FILE.json]

Each env is made with ``gymnasium.make`` (same wrappers for every env: TimeLimit,
OrderEnforcing), reset once, then stepped with pre-drawn uniform random actions;
resets at truncation are included. The median of the repeats is reported. The
target of issue 3: HalfCheetah-Energy0-v0 >= 80 % of HalfCheetah-v5.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
import warnings

import gymnasium as gym
import numpy as np

import motorsynergy.tasks  # noqa: F401  (registers motorsynergy/* ids)

ENVS = (
    "HalfCheetah-v5",
    "motorsynergy/HalfCheetah-Energy0-v0",
    "motorsynergy/FullCheetahHeavy-SymlossG-v4",
    "motorsynergy/RealArm7dof-Energy0-v0",
    "motorsynergy/AntRun-Energy0-v0",
    "Ant-v5",
)


def steps_per_second(env_id: str, steps: int, seed: int = 0) -> float:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        env = gym.make(env_id)
    env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    actions = rng.uniform(-1, 1, (steps, *env.action_space.shape)).astype(np.float32)
    start = time.perf_counter()
    for a in actions:
        _, _, terminated, truncated, _ = env.step(a)
        if terminated or truncated:
            env.reset()
    elapsed = time.perf_counter() - start
    env.close()
    return steps / elapsed


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=20000)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--out", default=None)
    args = parser.parse_args()
    results: dict[str, list[float]] = {e: [] for e in ENVS}
    for _ in range(args.repeats):  # interleaved, so machine noise hits every env alike
        for env_id in ENVS:
            steps = args.steps if "Ant" not in env_id else args.steps // 4
            results[env_id].append(steps_per_second(env_id, steps))
    medians = {e: statistics.median(v) for e, v in results.items()}
    base = medians["HalfCheetah-v5"]
    for env_id, value in medians.items():
        runs = ", ".join(f"{v:,.0f}" for v in results[env_id])
        print(f"{env_id:45s} {value:10,.0f} steps/s  ({value / base:5.1%} of HalfCheetah-v5; runs {runs})")
    ratio = medians["motorsynergy/HalfCheetah-Energy0-v0"] / base
    print(
        "target HalfCheetah-Energy0-v0 >= 80% of HalfCheetah-v5: "
        f"{'met' if ratio >= 0.8 else 'NOT met'} ({ratio:.1%})"
    )
    if args.out:
        with open(args.out, "w") as f:
            json.dump({"median_steps_per_s": medians, "runs": results, "ratio": ratio}, f, indent=2)


if __name__ == "__main__":
    main()
