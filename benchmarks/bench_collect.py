"""What a collected checkpoint costs besides its rollouts: loading its policy, and writing its file.

The collect stage of a job (docs/pipeline.md) loads each checkpoint's policy, runs its 10 x 1000-step
rollouts and writes ``rollouts/<epoch>.npz``. Two of those costs are not physics and were changed:

* **load**: ``fresh`` builds and jits the policy program for every checkpoint (as before; the persistent
  compilation cache still spares the compile, not the trace and the load), ``cached`` reuses the one program of
  the learner shape (:func:`motorsynergy.rl.policy.load_policy` now);
* **write**: ``deflated`` zips the arrays with deflate (as before), ``stored`` without
  (:func:`motorsynergy.rundata.save_rollouts` now); the file sizes are reported.

In one process, for every checkpoint of ``--run`` and ``--rounds`` rounds, each pair is measured back to back,
the order alternating from round to round (robust to the machine's slow drifts); the rollouts of the checkpoint
are timed once per round for scale. Reported: the median per checkpoint (wall and CPU) of each variant, the
summed saving over the run's checkpoints, and whether the rollouts of a cached and a fresh program are equal.
Run it on one core, XLA single-threaded, on a trained run (the quick plan's or ``make demo``'s)::

    XLA_FLAGS="--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1" taskset -c 1 \\
        .venv/bin/python benchmarks/bench_collect.py --run <results>/<experiment>/<env>/<algo>/seed-1 \\
        --out benchmarks/out/collect.json
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from motorsynergy.rl import list_checkpoints, load_policy
from motorsynergy.rl import policy as policy_module
from motorsynergy.rollouts import CollectConfig, collect_policy, make_env
from motorsynergy.rollouts.dispatch import use_compilation_cache
from motorsynergy.rundata import load_rollouts, save_rollouts


def timed(fn: Callable[..., object], *args: object, **kwargs: object) -> tuple[object, float, float]:
    """``fn(*args, **kwargs)``'s result, wall seconds and CPU seconds of this process."""
    wall, cpu = time.perf_counter(), time.process_time()
    out = fn(*args, **kwargs)
    return out, time.perf_counter() - wall, time.process_time() - cpu


def load_fresh(checkpoint: Path, obs: np.ndarray):
    policy_module._cached_policy_program.cache_clear()
    policy = load_policy(checkpoint)
    np.asarray(policy.act(obs))  # the first call traces (or loads) the program
    return policy


def load_cached(checkpoint: Path, obs: np.ndarray):
    policy = load_policy(checkpoint)
    np.asarray(policy.act(obs))
    return policy


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--run", required=True, type=Path, help="a trained run folder (with checkpoints/)")
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--out", type=Path)
    args = parser.parse_args()
    use_compilation_cache()  # as a job does
    checkpoints = list_checkpoints(args.run)
    first = load_policy(checkpoints[0][1])
    config = CollectConfig()
    envs = [make_env(first.env_id, first.env_kwargs) for _ in range(config.n_episodes)]
    obs = np.zeros((config.n_episodes, first.obs_dim), np.float32)
    times: dict[str, list[tuple[float, float]]] = {k: [] for k in
                                                   ("load_fresh", "load_cached", "rollout", "write_deflated",
                                                    "write_stored")}
    sizes: dict[str, list[int]] = {"write_deflated": [], "write_stored": []}
    equal = True
    folder = Path(tempfile.mkdtemp())
    wall0, cpu0 = time.perf_counter(), time.process_time()
    for round_index in range(args.rounds):
        for index, (epoch, checkpoint) in enumerate(checkpoints):
            flip = (round_index + index) % 2 == 1
            loads = [("load_fresh", load_fresh), ("load_cached", load_cached)]
            policies = {}
            for name, fn in (loads[::-1] if flip else loads):
                policies[name], wall, cpu = timed(fn, checkpoint, obs)
                times[name].append((wall, cpu))
            rollouts, wall, cpu = timed(collect_policy, policies["load_cached"], first.env_id, first.env_kwargs,
                                        config, epoch=epoch, envs=envs)
            times["rollout"].append((wall, cpu))
            if round_index == 0 and index in (0, len(checkpoints) - 1):
                again = collect_policy(policies["load_fresh"], first.env_id, first.env_kwargs, config,
                                       epoch=epoch, envs=envs)
                equal &= all(np.array_equal(getattr(rollouts, k), getattr(again, k), equal_nan=True)
                             for k in ("actions", "observations", "applied_actions"))
            writes = [("write_deflated", True), ("write_stored", False)]
            for name, compress in (writes[::-1] if flip else writes):
                path = folder / f"{name}-{epoch}.npz"
                _, wall, cpu = timed(save_rollouts, path, rollouts, compress=compress)
                times[name].append((wall, cpu))
                sizes[name].append(path.stat().st_size)
                load_rollouts(path)  # both kinds read back
    total_wall, total_cpu = time.perf_counter() - wall0, time.process_time() - cpu0
    n = len(checkpoints)
    median = {k: {"wall_ms": 1e3 * statistics.median(w for w, _ in v),
                  "cpu_ms": 1e3 * statistics.median(c for _, c in v)} for k, v in times.items()}
    result = {
        "run": str(args.run), "checkpoints": n, "rounds": args.rounds,
        "machine": platform.processor() or platform.machine(),
        "date": time.strftime("%Y-%m-%d"), "median_per_checkpoint": median,
        "size_mb": {k: statistics.median(v) / 1e6 for k, v in sizes.items()},
        "saving_per_run_s": {
            "load": n * (median["load_fresh"]["wall_ms"] - median["load_cached"]["wall_ms"]) / 1e3,
            "write": n * (median["write_deflated"]["wall_ms"] - median["write_stored"]["wall_ms"]) / 1e3,
            "rollouts": n * median["rollout"]["wall_ms"] / 1e3,
        },
        "cached_equals_fresh": bool(equal), "wall_s": total_wall, "cpu_s": total_cpu,
    }
    for name, m in median.items():
        print(f"{name:15s} {m['wall_ms']:9.1f} ms wall  {m['cpu_ms']:9.1f} ms CPU  (median per checkpoint)")
    print(f"file size: deflated {result['size_mb']['write_deflated']:.2f} MB, "
          f"stored {result['size_mb']['write_stored']:.2f} MB")
    s = result["saving_per_run_s"]
    print(f"over the run's {n} checkpoints: load saves {s['load']:.2f} s, write saves {s['write']:.2f} s, "
          f"against {s['rollouts']:.1f} s of rollouts; cached program's rollouts equal a fresh one's: {equal}")
    print(f"benchmark: {total_wall:.0f} s wall, {total_cpu:.0f} s CPU")
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(result, indent=2) + "\n")


if __name__ == "__main__":
    main()
