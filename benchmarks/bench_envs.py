"""Env-steps per second of motorsynergy envs against Gymnasium's HalfCheetah-v5, in one run.

Usage::

    PYTHONPATH=src python benchmarks/bench_envs.py [--steps 5000] [--repeats 15] [--out FILE.json]

Each env is made with ``gymnasium.make`` (same wrappers for every env: TimeLimit,
OrderEnforcing), reset once, then stepped with pre-drawn uniform random actions;
resets at truncation are included. A repeat times every env once, in an order that
rotates between repeats; the ratio to HalfCheetah-v5 is taken within each repeat
(paired, seconds apart) and its median reported, so that load from other processes
on a shared machine cancels out. The target of issue 3: HalfCheetah-Energy0-v0 >= 80 %
of HalfCheetah-v5.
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
    parser.add_argument("--steps", type=int, default=5000, help="steps per env per repeat (ants: a quarter)")
    parser.add_argument("--repeats", type=int, default=15)
    parser.add_argument("--out", default=None)
    args = parser.parse_args()
    results: dict[str, list[float]] = {e: [] for e in ENVS}
    for r in range(args.repeats):  # interleaved, so machine noise hits every env alike
        order = ENVS[r % len(ENVS) :] + ENVS[: r % len(ENVS)]
        for env_id in order:
            steps = args.steps if "Ant" not in env_id else args.steps // 4
            results[env_id].append(steps_per_second(env_id, steps))
    medians = {e: statistics.median(v) for e, v in results.items()}
    base = results["HalfCheetah-v5"]
    ratios = {e: statistics.median(x / b for x, b in zip(v, base, strict=True)) for e, v in results.items()}
    for env_id, value in medians.items():
        print(f"{env_id:45s} {value:10,.0f} steps/s (median)  {ratios[env_id]:6.1%} of HalfCheetah-v5 (paired)")
    ratio = ratios["motorsynergy/HalfCheetah-Energy0-v0"]
    print(
        "target HalfCheetah-Energy0-v0 >= 80% of HalfCheetah-v5: "
        f"{'met' if ratio >= 0.8 else 'NOT met'} ({ratio:.1%})"
    )
    if args.out:
        with open(args.out, "w") as f:
            json.dump({"median_steps_per_s": medians, "paired_ratio": ratios, "runs": results}, f, indent=2)


if __name__ == "__main__":
    main()
