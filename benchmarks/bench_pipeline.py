"""Collect + analyze of a 30-checkpoint HalfCheetah run (10 x 1000 steps per checkpoint) on one core.

Acceptance (issue 5): <= 60 s, reported beside the cost of the same rollouts with unbatched
inference (each episode alone, one policy call per step), measured in the same run.

The 30 checkpoints are real ``motorsynergy.rl`` checkpoints of reference size (SAC, 256x256),
made by ``rl.train`` with one gradient step per epoch, so their policies are essentially
untrained (this measures the pipeline, not the agent). Making them is not timed.

    XLA_FLAGS="--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1" \\
        PYTHONPATH=src python benchmarks/bench_pipeline.py [--out benchmarks/out/pipeline] [--baseline 30]

``--baseline K`` times the unbatched collection on the first K checkpoints and scales it to 30
(default 30: all of them, no scaling); the env alone (same steps, precomputed actions, nothing
stored) is timed on as many and scaled the same way: the floor no collection can beat.
Results go to stdout and ``<out>/bench_pipeline.json``.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
import time
from pathlib import Path

import numpy as np

os.environ.setdefault("XLA_FLAGS", "--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1")

from motorsynergy.experiments import Progress, analyze_run_stage, collect_run
from motorsynergy.fileio import atomic_write_json
from motorsynergy.rollouts import CollectConfig, make_env, reset_seeds_for
from motorsynergy.rollouts.dispatch import prefer_sync_dispatch
from motorsynergy.rundata import run_dir

N_CHECKPOINTS = 30
CONFIG = CollectConfig(n_episodes=10, n_steps=1000)


def _pin_one_core() -> str:
    if hasattr(os, "sched_setaffinity"):
        cpu = sorted(os.sched_getaffinity(0))[-1]
        os.sched_setaffinity(0, {cpu})
        return f"pinned to cpu {cpu}"
    return "not pinned (no sched_setaffinity)"


def _env_id(requested: str) -> str:
    """The paper's HalfCheetah task when the tasks layer provides it, else the test wrapper of HalfCheetah-v5."""
    try:
        make_env(requested).close()
        return requested
    except Exception as exc:  # the tasks layer is missing or does not know the id
        sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
        from test_rollouts_support import register_test_env

        print(f"note: {requested} unavailable ({exc}); using HalfCheetah-v5 with derived info terms")
        return register_test_env()


def make_checkpoints(results: Path, env_id: str) -> Path:
    """30 reference-size SAC checkpoints (one gradient step per epoch)."""
    from motorsynergy import rl

    config = rl.default_config(
        env_id=env_id, algo="sac", seeds=(1,), epochs=N_CHECKPOINTS, epoch_length=1, checkpoint_every=1,
        warmup_steps=256, batch_size=256, buffer_size=1024, eval_episodes=0, results=str(results),
        experiment="bench", algo_config=rl.SACConfig(hidden=(256, 256)),
    )
    return rl.train(config)[0]


def unbatched(checkpoint: Path, envs: list) -> float:
    """One episode after another, one policy call on a (1, obs_dim) batch per step; returns seconds."""
    from motorsynergy.rl import load_policy

    started = time.perf_counter()
    policy = load_policy(checkpoint)
    for env, seed in zip(envs, reset_seeds_for(CONFIG), strict=True):
        obs, _ = env.reset(seed=int(seed))
        for _ in range(CONFIG.n_steps):
            action = policy.env_action(np.asarray(policy.act(obs[None].astype(np.float32)))[0])
            obs, _, terminated, truncated, _ = env.step(action)
            if terminated or truncated:
                break
    return time.perf_counter() - started


def env_floor(envs: list) -> float:
    """The same 10 x 1000 env steps with precomputed actions and no policy, no storage; returns seconds."""
    actions = np.random.default_rng(0).uniform(-1, 1, (CONFIG.n_steps, *envs[0].action_space.shape))
    started = time.perf_counter()
    for env, seed in zip(envs, reset_seeds_for(CONFIG), strict=True):
        env.reset(seed=int(seed))
        for action in actions:
            env.step(action)
    return time.perf_counter() - started


def main() -> int:
    prefer_sync_dispatch()  # as `motorsynergy collect` does; the checkpoints are made in this process too
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n", 1)[0])
    parser.add_argument("--out", default="benchmarks/out/pipeline")
    parser.add_argument("--env", default="HalfCheetah-Energy0-v0")
    parser.add_argument("--baseline", type=int, default=N_CHECKPOINTS, help="checkpoints timed unbatched")
    parser.add_argument("--repeats", type=int, default=1, help="repeats of the batched collect + analyze")
    args = parser.parse_args()
    out = Path(args.out)
    pinned = _pin_one_core()
    env_id = _env_id(args.env)
    run = run_dir(out / "results", "bench", env_id, "sac", 1)
    if not (run / "checkpoints" / f"{N_CHECKPOINTS:06d}").is_dir():
        shutil.rmtree(out / "results", ignore_errors=True)
        t0 = time.perf_counter()
        make_checkpoints(out / "results", env_id)
        print(f"made {N_CHECKPOINTS} checkpoints in {time.perf_counter() - t0:.1f} s (not timed)")

    batched = []
    for _ in range(args.repeats):
        for stale in ("rollouts", "synergy.csv", "synergy_long.csv", "pipeline.json"):
            target = run / stale
            shutil.rmtree(target) if target.is_dir() else target.unlink(missing_ok=True)
        t0 = time.perf_counter()
        report = collect_run(run, CONFIG, progress=Progress(None))
        t1 = time.perf_counter()
        analyze_run_stage(run, agent="HC", progress=Progress(None))
        t2 = time.perf_counter()
        assert len(report.collected) == N_CHECKPOINTS
        batched.append({"collect_s": t1 - t0, "analyze_s": t2 - t1, "total_s": t2 - t0})
        print(f"batched: collect {t1 - t0:.1f} s + analyze {t2 - t1:.1f} s = {t2 - t0:.1f} s")

    from motorsynergy.rl import list_checkpoints

    envs = [make_env(env_id) for _ in range(CONFIG.n_episodes)]
    timed = list_checkpoints(run)[: max(1, min(args.baseline, N_CHECKPOINTS))]
    seconds = [unbatched(path, envs) for _, path in timed]
    unbatched_total = float(np.mean(seconds)) * N_CHECKPOINTS
    floor_total = float(np.mean([env_floor(envs) for _ in timed])) * N_CHECKPOINTS
    steps = N_CHECKPOINTS * CONFIG.n_episodes * CONFIG.n_steps
    best = min(batched, key=lambda r: r["total_s"])
    result = {
        "env_id": env_id,
        "checkpoints": N_CHECKPOINTS,
        "episodes_x_steps": [CONFIG.n_episodes, CONFIG.n_steps],
        "policy": "SAC 256x256",
        "cpu": pinned,
        "batched": batched,
        "batched_best_total_s": best["total_s"],
        "batched_us_per_env_step": best["collect_s"] / steps * 1e6,
        "unbatched_checkpoints_timed": len(seconds),
        "unbatched_collect_s_for_30": unbatched_total,
        "unbatched_us_per_env_step": unbatched_total / steps * 1e6,
        "collect_speedup": unbatched_total / best["collect_s"],
        "env_only_s_for_30": floor_total,
        "env_only_us_per_env_step": floor_total / steps * 1e6,
        "target_s": 60.0,
        "meets_target": best["total_s"] <= 60.0,
    }
    print(json.dumps(result, indent=2))
    atomic_write_json(out / "bench_pipeline.json", result)
    return 0 if result["meets_target"] else 1


if __name__ == "__main__":
    sys.exit(main())
